//! egui's renderer on the window's device, shared by both ways to present ([`UiRenderer`]),
//! and the clear value of the panel's fill ([`clear_color`]).

/// egui's renderer and the device, queue and target format it draws with.
pub(crate) struct UiRenderer {
    /// The window's device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The format of the targets egui draws into.
    pub format: wgpu::TextureFormat,
    /// egui's renderer (its callback resources hold `ViewBlit` on the
    /// surface path).
    pub egui: egui_wgpu::Renderer,
}

impl UiRenderer {
    /// egui's renderer for targets of `format` on `device`.
    pub fn new(device: wgpu::Device, queue: wgpu::Queue, format: wgpu::TextureFormat) -> Self {
        let egui = egui_wgpu::Renderer::new(&device, format, egui_wgpu::RendererOptions::default());
        UiRenderer {
            device,
            queue,
            format,
            egui,
        }
    }

    /// Applies egui's texture uploads (they must never be dropped: egui asserts on it).
    /// Returns whether any texture changed (a cached layer must then be drawn again).
    pub fn update_textures(&mut self, textures: &mut egui::TexturesDelta) -> bool {
        let changed = !textures.set.is_empty();
        for (id, deltas) in textures.set.drain() {
            for delta in &deltas {
                self.egui
                    .update_texture(&self.device, &self.queue, id, delta);
            }
        }
        changed
    }

    /// Frees the textures egui no longer uses (after the frame that last used them).
    pub fn free_textures(&mut self, textures: &mut egui::TexturesDelta) {
        for id in textures.free.drain() {
            self.egui.free_texture(&id);
        }
    }
}

/// The clear value that shows as `fill` on a target of this kind: sRGB targets take linear
/// values (the hardware encodes them), the others take the bytes' gamma values as they are.
pub(crate) fn clear_color(fill: egui::Color32, srgb_target: bool) -> wgpu::Color {
    let [r, g, b, a] = if srgb_target {
        egui::Rgba::from(fill).to_array()
    } else {
        fill.to_normalized_gamma_f32()
    };
    wgpu::Color {
        r: f64::from(r),
        g: f64::from(g),
        b: f64::from(b),
        a: f64::from(a),
    }
}
