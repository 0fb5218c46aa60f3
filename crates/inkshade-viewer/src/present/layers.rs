//! egui's output cached in textures, one per layer around the 3D view, rendered again only
//! when what they hold changes ([`Layers`]), and the rectangles a layer can touch
//! ([`touched_rects`]).

use super::rect::PixelRect;
use super::textures::{pass, texture_layout, texture_pipeline};
use super::ui::UiRenderer;

/// A cached texture of egui's output: its primitives, rendered once and reused while they stay
/// the same (same hash, no texture change in between).
pub(crate) struct Layer {
    label: &'static str,
    texture: Option<(wgpu::Texture, wgpu::BindGroup)>,
    /// The window size the texture has.
    size: [u32; 2],
    /// Hash of the primitives it holds; `None` until it holds any.
    key: Option<u64>,
}

impl Layer {
    fn new(label: &'static str) -> Layer {
        Layer {
            label,
            texture: None,
            size: [0, 0],
            key: None,
        }
    }

    /// Forgets what the texture holds: the next [`refresh`] renders it again.
    pub fn forget(&mut self) {
        self.key = None;
    }

    /// The texture for a window of `size` and its bind group for [`Layers::over`] (handles),
    /// recreated and emptied when the size changed.
    pub fn texture(
        &mut self,
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        layout: &wgpu::BindGroupLayout,
        size: [u32; 2],
    ) -> (wgpu::Texture, wgpu::BindGroup) {
        if self.size != size {
            self.key = None;
            self.size = size;
            self.texture = None;
        }
        let label = self.label;
        self.texture
            .get_or_insert_with(|| {
                let texture = device.create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: wgpu::Extent3d {
                        width: size[0],
                        height: size[1],
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                        | wgpu::TextureUsages::COPY_SRC
                        | wgpu::TextureUsages::TEXTURE_BINDING,
                    view_formats: &[],
                });
                let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
                let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some(label),
                    layout,
                    entries: &[wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(&view),
                    }],
                });
                (texture, bind_group)
            })
            .clone()
    }
}

/// The window's fast path, where the surface can be copied into and has an 8-bit, non-sRGB
/// format: egui's output is cached in two layers around the 3D view, and the view itself is
/// copied into the frame, not drawn.
///
/// egui's fragment shader is costly on a software rasterizer (see `shaders/view_blit.wgsl`).
/// Measured with `perf` on lavapipe while the bunny spins in a 1280x720 window (2 cores), the
/// window's rasterizer threads spent about 30 ms of CPU a frame: about 15 for the panel, 11 for
/// the overlay's two lines of text and 5 for the view's blit. While the camera moves, the panel
/// and the overlay stay the same, so a frame is three copies and one small blend:
///
/// 1. `under` (the panel: every primitive before the view's callback), copied around the
///    view's rectangle;
/// 2. the 3D view, copied into its rectangle;
/// 3. `above` (the overlay and any popup: the primitives after the callback), drawn into a
///    transparent texture and blended over its bounding rectangle by `over`
///    (`shaders/ui_over.wgsl`), as egui would have blended it.
pub(crate) struct Layers {
    /// egui's output beneath the view.
    pub under: Layer,
    /// egui's output above the view.
    pub above: Layer,
    /// The layout of a layer's bind group.
    pub over_layout: wgpu::BindGroupLayout,
    /// Blends the `above` layer over a frame.
    pub over: wgpu::RenderPipeline,
}

impl Layers {
    /// Empty layers of `format`, and the pipeline that blends them.
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Layers {
        let over_layout = texture_layout(device, "inkshade ui over");
        let over = texture_pipeline(
            device,
            "inkshade ui over",
            include_str!("../shaders/ui_over.wgsl"),
            &over_layout,
            format,
            &[],
            Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
        );
        Layers {
            under: Layer::new("inkshade ui beneath the view"),
            above: Layer::new("inkshade ui above the view"),
            over_layout,
            over,
        }
    }
}

/// Most rectangles [`touched_rects`] returns; more are merged into one.
const MAX_TOUCHED_RECTS: usize = 16;

/// Pixel rectangles that together cover everything `jobs` can touch: each
/// triangle's bounds, clipped to its clip rectangle, merged into horizontal bands where they
/// overlap vertically (text lines and their backgrounds), rounded outward and clamped to the
/// `size` window. egui merges a layer's shapes into one mesh, so the overlay's top lines and
/// its messages at the bottom come as one mesh; bands keep the view between them out.
pub(crate) fn touched_rects(
    jobs: &[egui::ClippedPrimitive],
    ppp: f32,
    size: [u32; 2],
) -> Vec<PixelRect> {
    let mut rects = Vec::new();
    for job in jobs {
        match &job.primitive {
            egui::epaint::Primitive::Mesh(mesh) => {
                for tri in mesh.indices.chunks_exact(3) {
                    let mut r = egui::Rect::NOTHING;
                    for &i in tri {
                        if let Some(v) = mesh.vertices.get(i as usize) {
                            r.extend_with(v.pos);
                        }
                    }
                    let r = r.intersect(job.clip_rect);
                    if r.is_positive() {
                        rects.push(r);
                    }
                }
            }
            egui::epaint::Primitive::Callback(_) => rects.push(job.clip_rect),
        }
    }
    rects.sort_by(|a, b| a.min.y.total_cmp(&b.min.y));
    let mut bands: Vec<egui::Rect> = Vec::new();
    for r in rects {
        match bands.last_mut() {
            Some(band) if r.min.y <= band.max.y + 1.0 => *band = band.union(r),
            _ => bands.push(r),
        }
    }
    if bands.len() > MAX_TOUCHED_RECTS {
        let all = bands.iter().fold(egui::Rect::NOTHING, |a, b| a.union(*b));
        bands = vec![all];
    }
    bands
        .into_iter()
        .filter_map(|r| {
            let x0 = ((r.min.x * ppp).floor().max(0.0) as u32).min(size[0]);
            let y0 = ((r.min.y * ppp).floor().max(0.0) as u32).min(size[1]);
            let x1 = ((r.max.x * ppp).ceil().max(0.0) as u32).min(size[0]);
            let y1 = ((r.max.y * ppp).ceil().max(0.0) as u32).min(size[1]);
            (x1 > x0 && y1 > y0).then(|| PixelRect::from_corners(x0, y0, x1, y1))
        })
        .collect()
}

/// A hash of what `jobs` draw: clip rectangles, textures, vertices and indices. (A paint
/// callback hashes as its rectangle only.)
fn primitives_key(jobs: &[egui::ClippedPrimitive], size: [u32; 2], ppp: f32) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::hash::DefaultHasher::new();
    size.hash(&mut h);
    ppp.to_bits().hash(&mut h);
    for job in jobs {
        let r = job.clip_rect;
        [r.min.x, r.min.y, r.max.x, r.max.y]
            .map(f32::to_bits)
            .hash(&mut h);
        match &job.primitive {
            egui::epaint::Primitive::Mesh(mesh) => {
                mesh.texture_id.hash(&mut h);
                h.write(bytemuck::cast_slice(&mesh.vertices));
                h.write(bytemuck::cast_slice(&mesh.indices));
            }
            egui::epaint::Primitive::Callback(c) => {
                let r = c.rect;
                [r.min.x, r.min.y, r.max.x, r.max.y]
                    .map(f32::to_bits)
                    .hash(&mut h);
            }
        }
    }
    h.finish()
}

/// Where the view's paint callback splits `jobs` into the layer beneath the view (before it)
/// and the layer above (after it); `None` when there is no callback.
pub(crate) fn view_split(jobs: &[egui::ClippedPrimitive]) -> Option<usize> {
    jobs.iter()
        .position(|j| matches!(j.primitive, egui::epaint::Primitive::Callback(_)))
}

/// Renders `jobs` into `texture` (cleared to `fill`) unless `layer` already holds them, in a
/// submission of its own: egui's buffers hold one list of primitives at a time. Returns
/// whether it rendered.
pub(crate) fn refresh(
    layer: &mut Layer,
    ui: &mut UiRenderer,
    texture: &wgpu::Texture,
    jobs: &[egui::ClippedPrimitive],
    ppp: f32,
    fill: wgpu::Color,
    textures_changed: bool,
) -> bool {
    let key = primitives_key(jobs, layer.size, ppp);
    if !textures_changed && layer.key == Some(key) {
        return false;
    }
    let screen = egui_wgpu::ScreenDescriptor {
        size_in_pixels: layer.size,
        pixels_per_point: ppp,
    };
    let mut encoder = ui
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some(layer.label),
        });
    let extra = ui
        .egui
        .update_buffers(&ui.device, &ui.queue, &mut encoder, jobs, &screen);
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
    let mut rp = pass(&mut encoder, &view, wgpu::LoadOp::Clear(fill));
    ui.egui.render(&mut rp, jobs, &screen);
    drop(rp);
    ui.queue
        .submit(extra.into_iter().chain(std::iter::once(encoder.finish())));
    layer.key = Some(key);
    true
}

/// egui's paint callback at `rect`, clipped to `clip`, in the pixels of a `size` window at
/// `ppp` pixels per point: its viewport and its clip rectangle.
pub(super) fn callback_in_pixels(
    rect: egui::Rect,
    clip: egui::Rect,
    ppp: f32,
    size: [u32; 2],
) -> (
    egui::epaint::ViewportInPixels,
    egui::epaint::ViewportInPixels,
) {
    let info = egui::PaintCallbackInfo {
        viewport: rect,
        clip_rect: clip,
        pixels_per_point: ppp,
        screen_size_px: size,
    };
    (info.viewport_in_pixels(), info.clip_rect_in_pixels())
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui::epaint::{Mesh, Primitive, Vertex};
    use egui::{Color32, Pos2, Rect, pos2, vec2};

    /// A mesh job of one quad per rectangle, clipped to `clip`.
    fn quads(rects: &[Rect], clip: Rect) -> egui::ClippedPrimitive {
        let mut mesh = Mesh::default();
        for r in rects {
            mesh.add_colored_rect(*r, Color32::WHITE);
        }
        egui::ClippedPrimitive {
            clip_rect: clip,
            primitive: Primitive::Mesh(mesh),
        }
    }

    fn px(x: u32, y: u32, w: u32, h: u32) -> PixelRect {
        PixelRect::from_origin_size(x, y, w, h)
    }

    fn screen(w: f32, h: f32) -> Rect {
        Rect::from_min_size(Pos2::ZERO, vec2(w, h))
    }

    #[test]
    fn touched_rects_keep_the_gap_between_text_lines() {
        let top = Rect::from_min_max(pos2(10.0, 5.0), pos2(200.0, 30.0));
        let bottom = Rect::from_min_max(pos2(10.0, 170.0), pos2(120.0, 190.0));
        let rects = touched_rects(
            &[quads(&[top, bottom], screen(320.0, 200.0))],
            1.0,
            [320, 200],
        );
        assert_eq!(rects, vec![px(10, 5, 190, 25), px(10, 170, 110, 20)]);
        // Overlapping vertically: one band, the union.
        let beside = Rect::from_min_max(pos2(250.0, 20.0), pos2(300.0, 40.0));
        let rects = touched_rects(
            &[quads(&[top, beside], screen(320.0, 200.0))],
            1.0,
            [320, 200],
        );
        assert_eq!(rects, vec![px(10, 5, 290, 35)]);
        // Clipped to the clip rectangle, scaled by the pixels per point, rounded outward.
        let clip = Rect::from_min_max(pos2(0.0, 0.0), pos2(100.0, 100.0));
        let rects = touched_rects(&[quads(&[top], clip)], 1.5, [480, 300]);
        assert_eq!(rects, vec![px(15, 7, 135, 38)]);
        // Outside the window: nothing.
        let away = Rect::from_min_max(pos2(400.0, 10.0), pos2(500.0, 20.0));
        assert!(touched_rects(&[quads(&[away], screen(600.0, 200.0))], 1.0, [320, 200]).is_empty());
        // Many bands merge into one.
        let many: Vec<Rect> = (0..40)
            .map(|i| Rect::from_min_size(pos2(0.0, i as f32 * 5.0), vec2(10.0, 2.0)))
            .collect();
        let rects = touched_rects(&[quads(&many, screen(320.0, 300.0))], 1.0, [320, 300]);
        assert_eq!(rects, vec![px(0, 0, 10, 197)]);
    }

    #[test]
    fn primitives_key_follows_what_is_drawn() {
        let r = Rect::from_min_max(pos2(10.0, 5.0), pos2(200.0, 30.0));
        let a = quads(&[r], screen(320.0, 200.0));
        let key =
            |j: &egui::ClippedPrimitive| primitives_key(std::slice::from_ref(j), [320, 200], 1.0);
        assert_eq!(key(&a), key(&a.clone()));
        let mut b = a.clone();
        if let Primitive::Mesh(m) = &mut b.primitive {
            m.vertices[2] = Vertex {
                color: Color32::RED,
                ..m.vertices[2]
            };
        }
        assert_ne!(key(&a), key(&b));
        let mut c = a.clone();
        c.clip_rect = screen(321.0, 200.0);
        assert_ne!(key(&a), key(&c));
        assert_ne!(
            key(&a),
            primitives_key(std::slice::from_ref(&a), [320, 201], 1.0)
        );
    }
}
