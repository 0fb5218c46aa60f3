//! What the window shows on the wgpu surface path, composed on the window's own wgpu device:
//! egui's output and the texture that holds the 3D view ([`GpuCompositor`]).
//!
//! The 3D view comes from [`inkshade_gpu::Renderer`] on the render thread, with its own device,
//! as a read-back sRGB image, and is uploaded here into a texture. Two devices keep the
//! renderer untouched and let the render thread work while this thread draws the UI; on the
//! software adapters (lavapipe, llvmpipe) "GPU memory" is host memory, so the read-back is a
//! memory copy. The same path works on Vulkan and GL (whose surfaces cannot be copied from, so
//! nothing here reads the swapchain).
//!
//! Where the target can be copied into and has an 8-bit non-sRGB format, the fast path of
//! [`Layers`] copies the view into the frame and caches egui's output. Elsewhere the view is
//! drawn inside egui's pass by a paint callback ([`super::view_blit::ViewCallback`]).

use inkshade_gpu::Image;

use super::layers::{Layers, callback_in_pixels, refresh, touched_rects, view_split};
use super::pixels::well_formed;
use super::rect::PixelRect;
use super::textures::{copy_rect, pass};
use super::ui::UiRenderer;
use super::view_blit::ViewBlit;

/// The texture holding the latest 3D frame.
struct ViewTexture {
    texture: wgpu::Texture,
    width: u32,
    height: u32,
}
/// The `above` layer's bind group, and the pixel rectangles to blend it over.
type Over = (wgpu::BindGroup, Vec<PixelRect>);

/// egui's renderer, the view texture and the cached layers, on one device.
pub(crate) struct GpuCompositor {
    ui: UiRenderer,
    view: Option<ViewTexture>,
    /// The format of the view texture: the frame's on the fast path, else `Rgba8Unorm`.
    view_format: wgpu::TextureFormat,
    /// Scratch for swizzling a frame's bytes into `view_format`.
    swizzled: Vec<u8>,
    /// The cached UI layers of the fast path (`None` where the frames cannot take it: every
    /// frame then draws the whole UI).
    layers: Option<Layers>,
}

/// Whether frames of `format` and `usage` can take the fast path of [`Layers`].
pub(crate) fn fast_path_possible(format: wgpu::TextureFormat, usage: wgpu::TextureUsages) -> bool {
    usage.contains(wgpu::TextureUsages::COPY_DST)
        && matches!(
            format,
            wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Rgba8Unorm
        )
}

impl GpuCompositor {
    /// A compositor drawing into frames of `format`; `fast` turns on the fast path of
    /// [`Layers`] (the frames must then allow COPY_DST and have a format that
    /// [`fast_path_possible`] accepts).
    pub fn new(
        device: wgpu::Device,
        queue: wgpu::Queue,
        format: wgpu::TextureFormat,
        fast: bool,
    ) -> GpuCompositor {
        let fast = fast && fast_path_possible(format, wgpu::TextureUsages::COPY_DST);
        let mut ui = UiRenderer::new(device, queue, format);
        ui.egui
            .callback_resources
            .insert(ViewBlit::new(&ui.device, format));
        let layers = fast.then(|| Layers::new(&ui.device, format));
        GpuCompositor {
            ui,
            view: None,
            view_format: if fast {
                format
            } else {
                wgpu::TextureFormat::Rgba8Unorm
            },
            swizzled: Vec::new(),
            layers,
        }
    }

    /// The device it draws with.
    pub fn device(&self) -> &wgpu::Device {
        &self.ui.device
    }

    /// The queue it submits to.
    pub fn queue(&self) -> &wgpu::Queue {
        &self.ui.queue
    }

    /// Whether the fast path is on.
    pub fn fast(&self) -> bool {
        self.layers.is_some()
    }

    /// Whether a 3D frame has been uploaded ([`super::view_blit::ViewCallback`] draws the
    /// latest).
    pub fn has_view(&self) -> bool {
        self.view.is_some()
    }

    /// Takes a 3D frame: uploads it, (re)creating the texture when the size changed. A
    /// malformed image is ignored (the previous frame stays on show).
    pub fn upload_view(&mut self, image: Image) {
        let (w, h) = (image.width, image.height);
        if !well_formed(&image) {
            return;
        }
        let same = self
            .view
            .as_ref()
            .is_some_and(|v| v.width == w && v.height == h);
        if !same {
            let texture = self.ui.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("inkshade 3D view"),
                size: wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: self.view_format,
                usage: wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_DST
                    | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            });
            let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
            if let Some(blit) = self.ui.egui.callback_resources.get_mut::<ViewBlit>() {
                blit.show(&self.ui.device, &view);
            }
            self.view = Some(ViewTexture {
                texture,
                width: w,
                height: h,
            });
        }
        let Some(v) = self.view.as_ref() else {
            return;
        };
        let bytes = if self.view_format == wgpu::TextureFormat::Bgra8Unorm {
            self.swizzled.clear();
            self.swizzled.extend(
                image
                    .rgba8
                    .chunks_exact(4)
                    .flat_map(|p| [p[2], p[1], p[0], p[3]]),
            );
            &self.swizzled
        } else {
            &image.rgba8
        };
        self.ui.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &v.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            bytes,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(w * 4),
                rows_per_image: Some(h),
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
    }

    /// Draws `jobs` into `frame` (a window-sized render target) over `fill`, on the fast path
    /// (see [`Layers`]) where it can. `textures_changed`: egui's textures changed since the
    /// last frame (see [`UiRenderer::update_textures`]).
    pub fn draw(
        &mut self,
        frame: &wgpu::Texture,
        jobs: &[egui::ClippedPrimitive],
        ppp: f32,
        fill: wgpu::Color,
        textures_changed: bool,
    ) {
        let size = [frame.width(), frame.height()];
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: size,
            pixels_per_point: ppp,
        };
        let target = frame.create_view(&wgpu::TextureViewDescriptor::default());
        let mut encoder = self
            .ui
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("inkshade viewer ui"),
            });
        // The view's callback splits the primitives into those beneath and above the view.
        let fast = match view_split(jobs) {
            Some(k) if self.layers.is_some() => {
                Some(self.fast_layers(&mut encoder, frame, jobs, k, ppp, fill, textures_changed))
            }
            _ => None,
        };
        let (load, drawn, over) = match fast {
            Some((drawn, over)) => (wgpu::LoadOp::Load, drawn, over),
            None => (wgpu::LoadOp::Clear(fill), jobs, None),
        };
        let ui = &mut self.ui;
        let extra = ui
            .egui
            .update_buffers(&ui.device, &ui.queue, &mut encoder, drawn, &screen);
        let mut pass = pass(&mut encoder, &target, load);
        ui.egui.render(&mut pass, drawn, &screen);
        if let (Some((bind_group, rects)), Some(layers)) = (over, &self.layers) {
            pass.set_viewport(0.0, 0.0, size[0] as f32, size[1] as f32, 0.0, 1.0);
            pass.set_pipeline(&layers.over);
            pass.set_bind_group(0, &bind_group, &[]);
            for r in rects {
                pass.set_scissor_rect(r.x0(), r.y0(), r.width(), r.height());
                pass.draw(0..3, 0..1);
            }
        }
        drop(pass);
        ui.queue
            .submit(extra.into_iter().chain(std::iter::once(encoder.finish())));
    }

    /// The fast path's copies into `frame`, refreshing the layers whose primitives changed.
    /// Returns the primitives egui still has to draw into the frame (the view's callback when
    /// the view could not be copied, else nothing), and the `above` layer's bind group and
    /// the rectangles to blend, if any.
    #[allow(clippy::too_many_arguments)]
    fn fast_layers<'j>(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &wgpu::Texture,
        jobs: &'j [egui::ClippedPrimitive],
        split: usize,
        ppp: f32,
        fill: wgpu::Color,
        textures_changed: bool,
    ) -> (&'j [egui::ClippedPrimitive], Option<Over>) {
        let size = [frame.width(), frame.height()];
        let (under_jobs, rest) = jobs.split_at(split);
        let (callback, above_jobs) = rest.split_at(1);
        let ui = &mut self.ui;
        let Some(layers) = self.layers.as_mut() else {
            return (jobs, None);
        };
        let (under, _) = layers
            .under
            .texture(&ui.device, ui.format, &layers.over_layout, size);
        refresh(
            &mut layers.under,
            ui,
            &under,
            under_jobs,
            ppp,
            fill,
            textures_changed,
        );
        let target = match (&callback[0].primitive, &self.view) {
            (egui::epaint::Primitive::Callback(cb), Some(view)) => {
                view_rect(frame, view, cb.rect, callback[0].clip_rect, ppp, size).map(|r| (view, r))
            }
            _ => None,
        };
        // The panel layer where the view does not go, then the view.
        match target {
            Some((view, r)) => {
                for piece in around(size, r) {
                    copy_rect(encoder, &under, [piece.x0(), piece.y0()], frame, piece);
                }
                copy_rect(encoder, &view.texture, [0, 0], frame, r);
            }
            None => copy_rect(encoder, &under, [0, 0], frame, PixelRect::of_size(size)),
        }
        let copied = target.is_some();
        let rects = touched_rects(above_jobs, ppp, size);
        let over = match rects.is_empty() {
            false => {
                let (above, bind_group) =
                    layers
                        .above
                        .texture(&ui.device, ui.format, &layers.over_layout, size);
                refresh(
                    &mut layers.above,
                    ui,
                    &above,
                    above_jobs,
                    ppp,
                    wgpu::Color::TRANSPARENT,
                    textures_changed,
                );
                Some((bind_group, rects))
            }
            true => None,
        };
        (if copied { &[] } else { callback }, over)
    }
}

/// Where the 3D view can be copied into the frame for egui's callback at `rect` (clipped to
/// `clip`): its pixel rectangle when it fits exactly (same format as `frame`,
/// same size as the callback's pixel viewport, inside the clip rectangle and the window);
/// otherwise `None`, and the callback draws it.
fn view_rect(
    frame: &wgpu::Texture,
    view: &ViewTexture,
    rect: egui::Rect,
    clip: egui::Rect,
    ppp: f32,
    size: [u32; 2],
) -> Option<PixelRect> {
    if view.texture.format() != frame.format() {
        return None;
    }
    let (v, c) = callback_in_pixels(rect, clip, ppp, size);
    let inside = v.left_px >= c.left_px.max(0)
        && v.top_px >= c.top_px.max(0)
        && v.left_px + v.width_px <= (c.left_px + c.width_px).min(size[0] as i32)
        && v.top_px + v.height_px <= (c.top_px + c.height_px).min(size[1] as i32);
    (inside && v.width_px == view.width as i32 && v.height_px == view.height as i32).then(|| {
        PixelRect::from_origin_size(v.left_px as u32, v.top_px as u32, view.width, view.height)
    })
}

/// The parts of a `size` window outside the rectangle `r` (which lies inside it): the bands
/// above and below it, and the pieces left and right of it, those not empty.
fn around(size: [u32; 2], r: PixelRect) -> Vec<PixelRect> {
    let [w, h] = size;
    [
        PixelRect::from_corners(0, 0, w, r.y0()),
        PixelRect::from_corners(0, r.y1(), w, h),
        PixelRect::from_corners(0, r.y0(), r.x0(), r.y1()),
        PixelRect::from_corners(r.x1(), r.y0(), w, r.y1()),
    ]
    .into_iter()
    .filter(|p| !p.is_empty())
    .collect()
}

impl AsMut<UiRenderer> for GpuCompositor {
    fn as_mut(&mut self) -> &mut UiRenderer {
        &mut self.ui
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn around_a_rectangle_the_pieces_tile_the_rest_of_the_window() {
        let size = [40, 30];
        for [x, y, w, h] in [
            [10, 0, 30, 30],
            [5, 7, 20, 10],
            [0, 0, 40, 30],
            [0, 29, 1, 1],
            [39, 0, 1, 30],
        ] {
            let r = PixelRect::from_origin_size(x, y, w, h);
            let pieces = around(size, r);
            let mut hits = vec![0u8; 40 * 30];
            for p in pieces.iter().copied().chain(std::iter::once(r)) {
                assert!(p.x1() <= size[0] && p.y1() <= size[1], "{r:?}: {pieces:?}");
                for py in p.y0()..p.y1() {
                    for px in p.x0()..p.x1() {
                        hits[(py * 40 + px) as usize] += 1;
                    }
                }
            }
            assert!(hits.iter().all(|&n| n == 1), "{r:?}: {pieces:?}");
        }
    }
}
