//! What the window shows, composed on the window's own wgpu device: egui's output and the
//! texture that holds the 3D view.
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
//! drawn inside egui's pass by a paint callback ([`ViewCallback`]) with its own branch-free
//! pipeline (`shaders/view_blit.wgsl`), not as an egui image: egui's shader costs a software
//! rasterizer several times more per pixel (see the shader's header).

use inkshade_gpu::Image;

use crate::cpu_compose::{PxRect, Sources, ViewPlace, compose, intersect};

/// The texture holding the latest 3D frame.
struct ViewTexture {
    texture: wgpu::Texture,
    width: u32,
    height: u32,
}

/// The blit pipeline and the bind group of the current view texture, kept in egui's
/// callback resources so that [`ViewCallback`] can draw with them.
struct ViewBlit {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    bind_group: Option<wgpu::BindGroup>,
}

impl ViewBlit {
    fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> ViewBlit {
        let layout = texture_layout(device, "inkshade view blit");
        let constants = [("DECODE_SRGB", if format.is_srgb() { 1.0 } else { 0.0 })];
        let pipeline = texture_pipeline(
            device,
            "inkshade view blit",
            include_str!("shaders/view_blit.wgsl"),
            &layout,
            format,
            &constants,
            None,
        );
        ViewBlit {
            pipeline,
            layout,
            bind_group: None,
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

/// Draws the latest 3D frame over the callback's rectangle (egui sets the viewport to it).
pub(crate) struct ViewCallback;

impl egui_wgpu::CallbackTrait for ViewCallback {
    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        let Some(blit) = resources.get::<ViewBlit>() else {
            return;
        };
        let Some(bind_group) = &blit.bind_group else {
            return;
        };
        pass.set_pipeline(&blit.pipeline);
        pass.set_bind_group(0, bind_group, &[]);
        pass.draw(0..3, 0..1);
    }
}

/// A cached texture of egui's output: its primitives, rendered once and reused while they stay
/// the same (same hash, no texture change in between).
struct Layer {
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

    /// The texture for a window of `size` and its bind group for [`Layers::over`] (handles),
    /// recreated and emptied when the size changed.
    fn texture(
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
struct Layers {
    under: Layer,
    above: Layer,
    over_layout: wgpu::BindGroupLayout,
    over: wgpu::RenderPipeline,
}

impl Layers {
    fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Layers {
        let over_layout = texture_layout(device, "inkshade ui over");
        let over = texture_pipeline(
            device,
            "inkshade ui over",
            include_str!("shaders/ui_over.wgsl"),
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

/// The `above` layer's bind group, and the pixel rectangles `[x, y, w, h]` to blend it over.
type Over = (wgpu::BindGroup, Vec<[u32; 4]>);

/// A pipeline of `source`'s `vs_main` and `fs_main` (one triangle over the viewport, no vertex
/// buffers) into one `format` target with `blend`, its texture bound by `layout`
/// ([`texture_layout`]), with the override `constants`.
fn texture_pipeline(
    device: &wgpu::Device,
    label: &str,
    source: &str,
    layout: &wgpu::BindGroupLayout,
    format: wgpu::TextureFormat,
    constants: &[(&str, f64)],
    blend: Option<wgpu::BlendState>,
) -> wgpu::RenderPipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[Some(layout)],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_main"),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            buffers: &[],
        },
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs_main"),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants,
                ..Default::default()
            },
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        multiview_mask: None,
        cache: None,
    })
}

/// A bind group layout with one unfilterable 2D texture for the fragment stage.
fn texture_layout(device: &wgpu::Device, label: &str) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        }],
    })
}

/// Most rectangles [`touched_rects`] returns; more are merged into one.
const MAX_TOUCHED_RECTS: usize = 16;

/// Pixel rectangles `[x, y, w, h]` that together cover everything `jobs` can touch: each
/// triangle's bounds, clipped to its clip rectangle, merged into horizontal bands where they
/// overlap vertically (text lines and their backgrounds), rounded outward and clamped to the
/// `size` window. egui merges a layer's shapes into one mesh, so the overlay's top lines and
/// its messages at the bottom come as one mesh; bands keep the view between them out.
fn touched_rects(jobs: &[egui::ClippedPrimitive], ppp: f32, size: [u32; 2]) -> Vec<[u32; 4]> {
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
            (x1 > x0 && y1 > y0).then_some([x0, y0, x1 - x0, y1 - y0])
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

/// egui's renderer, the view texture and the cached layers, on one device.
pub(crate) struct Compositor {
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// The format of the frames drawn into.
    format: wgpu::TextureFormat,
    egui: egui_wgpu::Renderer,
    view: Option<ViewTexture>,
    /// The format of the view texture: the frame's on the fast path, else `Rgba8Unorm`.
    view_format: wgpu::TextureFormat,
    /// Scratch for swizzling a frame's bytes into `view_format`.
    swizzled: Vec<u8>,
    /// The cached UI layers of the fast path (`None` where the frames cannot take it).
    layers: Option<Layers>,
    /// The software present path's state (`None` when drawing into wgpu frames).
    cpu: Option<CpuSide>,
}

/// What the software present path keeps on the CPU (see `cpu_compose.rs`).
#[derive(Default)]
struct CpuSide {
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
    above: Vec<PxRect>,
    under_serial: u64,
    above_serial: u64,
}

/// Whether frames of `format` and `usage` can take the fast path of [`Layers`].
pub(crate) fn fast_path_possible(format: wgpu::TextureFormat, usage: wgpu::TextureUsages) -> bool {
    usage.contains(wgpu::TextureUsages::COPY_DST)
        && matches!(
            format,
            wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Rgba8Unorm
        )
}

impl Compositor {
    /// A compositor drawing into frames of `format`; `fast` turns on the fast path of
    /// [`Layers`] (the frames must then allow COPY_DST and have a format that
    /// [`fast_path_possible`] accepts).
    pub fn new(
        device: wgpu::Device,
        queue: wgpu::Queue,
        format: wgpu::TextureFormat,
        fast: bool,
    ) -> Compositor {
        let fast = fast && fast_path_possible(format, wgpu::TextureUsages::COPY_DST);
        let mut egui =
            egui_wgpu::Renderer::new(&device, format, egui_wgpu::RendererOptions::default());
        egui.callback_resources
            .insert(ViewBlit::new(&device, format));
        let layers = fast.then(|| Layers::new(&device, format));
        Compositor {
            device,
            queue,
            format,
            egui,
            view: None,
            view_format: if fast {
                format
            } else {
                wgpu::TextureFormat::Rgba8Unorm
            },
            swizzled: Vec::new(),
            layers,
            cpu: None,
        }
    }

    /// A compositor for the software present path ([`Compositor::compose_cpu`]): egui's
    /// layers are drawn on `device` into `Bgra8Unorm` textures and read back when they
    /// change; the view and the window's picture stay on the CPU.
    pub fn new_cpu(device: wgpu::Device, queue: wgpu::Queue) -> Compositor {
        let mut comp = Compositor::new(device, queue, wgpu::TextureFormat::Bgra8Unorm, true);
        comp.cpu = Some(CpuSide::default());
        comp
    }

    /// The device it draws with.
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    /// The queue it submits to.
    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    /// Whether the fast path is on.
    pub fn fast(&self) -> bool {
        self.layers.is_some()
    }

    /// Applies egui's texture uploads (they must never be dropped: egui asserts on it).
    /// Returns whether any texture changed, for [`Compositor::draw`].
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

    /// Whether a 3D frame has been uploaded ([`ViewCallback`] draws the latest).
    pub fn has_view(&self) -> bool {
        self.view.is_some() || self.cpu.as_ref().is_some_and(|c| c.view.is_some())
    }

    /// Takes a 3D frame: uploads it, (re)creating the texture when the size changed, or on
    /// the software present path keeps it. A malformed image is ignored (the previous frame
    /// stays on show).
    pub fn upload_view(&mut self, image: Image) {
        let (w, h) = (image.width, image.height);
        if w == 0 || h == 0 || image.rgba8.len() != w as usize * h as usize * 4 {
            return;
        }
        if let Some(cpu) = self.cpu.as_mut() {
            cpu.view = Some(image);
            cpu.view_serial += 1;
            return;
        }
        let same = self
            .view
            .as_ref()
            .is_some_and(|v| v.width == w && v.height == h);
        if !same {
            let texture = self.device.create_texture(&wgpu::TextureDescriptor {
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
            if let Some(blit) = self.egui.callback_resources.get_mut::<ViewBlit>() {
                blit.bind_group = Some(self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("inkshade 3D view"),
                    layout: &blit.layout,
                    entries: &[wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(&view),
                    }],
                }));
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
        self.queue.write_texture(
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
    /// last frame (see [`Compositor::update_textures`]).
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
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("inkshade viewer ui"),
            });
        // The view's callback splits the primitives into those beneath and above the view.
        let split = jobs
            .iter()
            .position(|j| matches!(j.primitive, egui::epaint::Primitive::Callback(_)));
        let fast = match split {
            Some(k) if self.layers.is_some() => {
                Some(self.fast_layers(&mut encoder, frame, jobs, k, ppp, fill, textures_changed))
            }
            _ => None,
        };
        let (load, drawn, over) = match fast {
            Some((drawn, over)) => (wgpu::LoadOp::Load, drawn, over),
            None => (wgpu::LoadOp::Clear(fill), jobs, None),
        };
        let extra =
            self.egui
                .update_buffers(&self.device, &self.queue, &mut encoder, drawn, &screen);
        let mut pass = pass(&mut encoder, &target, load);
        self.egui.render(&mut pass, drawn, &screen);
        if let (Some((bind_group, rects)), Some(layers)) = (over, &self.layers) {
            pass.set_viewport(0.0, 0.0, size[0] as f32, size[1] as f32, 0.0, 1.0);
            pass.set_pipeline(&layers.over);
            pass.set_bind_group(0, &bind_group, &[]);
            for [x, y, w, h] in rects {
                pass.set_scissor_rect(x, y, w, h);
                pass.draw(0..3, 0..1);
            }
        }
        drop(pass);
        self.queue
            .submit(extra.into_iter().chain(std::iter::once(encoder.finish())));
    }

    /// The software present path: refreshes egui's layers (and their CPU copies) for a window
    /// of `size`, takes the window's buffer from `buffer` (the buffer, `size[0] * size[1]`
    /// pixels, and whether it still holds what was composed last time) and composes the
    /// rectangles that changed into it. Returns the buffer and the rectangles to present (the
    /// whole window when nothing changed: the redraw may be an exposure).
    ///
    /// # Errors
    /// When this is not a [`Compositor::new_cpu`] compositor, when a layer cannot be read
    /// back, or what `buffer` returns.
    #[allow(clippy::too_many_arguments)]
    pub fn compose_cpu<B, F>(
        &mut self,
        jobs: &[egui::ClippedPrimitive],
        ppp: f32,
        fill: wgpu::Color,
        textures_changed: bool,
        size: [u32; 2],
        buffer: F,
    ) -> Result<(B, Vec<PxRect>), String>
    where
        B: std::ops::DerefMut<Target = [u32]>,
        F: FnOnce() -> Result<(B, bool), String>,
    {
        let (Some(cpu), Some(layers)) = (self.cpu.as_mut(), self.layers.as_mut()) else {
            return Err("the window is not set up for software presenting".to_owned());
        };
        let pixels = size[0] as usize * size[1] as usize;
        let split = jobs
            .iter()
            .position(|j| matches!(j.primitive, egui::epaint::Primitive::Callback(_)));
        let (under_jobs, callback, above_jobs) = match split {
            Some(k) => (&jobs[..k], jobs.get(k), jobs.get(k + 1..).unwrap_or(&[])),
            None => (jobs, None, &[][..]),
        };
        let format = self.format;
        let (under, _) = layers
            .under
            .texture(&self.device, format, &layers.over_layout, size);
        let drawn = refresh(
            &mut layers.under,
            &mut self.egui,
            &self.device,
            &self.queue,
            &under,
            under_jobs,
            ppp,
            fill,
            textures_changed,
        );
        if drawn || cpu.under.len() != pixels {
            cpu.under = read_layer(&self.device, &self.queue, &under).inspect_err(|_| {
                layers.under.key = None;
            })?;
            cpu.under_serial += 1;
        }
        let rects = touched_rects(above_jobs, ppp, size);
        if !rects.is_empty() {
            let (above, _) = layers
                .above
                .texture(&self.device, format, &layers.over_layout, size);
            let drawn = refresh(
                &mut layers.above,
                &mut self.egui,
                &self.device,
                &self.queue,
                &above,
                above_jobs,
                ppp,
                wgpu::Color::TRANSPARENT,
                textures_changed,
            );
            if drawn || cpu.above.len() != pixels {
                cpu.above = read_layer(&self.device, &self.queue, &above).inspect_err(|_| {
                    layers.above.key = None;
                })?;
                cpu.above_serial += 1;
            }
        }
        let place = match callback.map(|c| (&c.primitive, c.clip_rect)) {
            Some((egui::epaint::Primitive::Callback(cb), clip)) if cpu.view.is_some() => {
                Some(view_place(cb.rect, clip, ppp, size))
            }
            _ => None,
        };
        let now = Shown {
            size,
            view_serial: cpu.view_serial,
            place,
            above: rects.clone(),
            under_serial: cpu.under_serial,
            above_serial: cpu.above_serial,
        };
        let unchanged = cpu.shown.as_ref() == Some(&now);
        let shown = cpu.shown.take();
        let (mut out, kept) = buffer()?;
        let window = [0, 0, size[0], size[1]];
        if unchanged && kept {
            // Nothing to compose; present it all again all the same (the X server may have
            // lost the window's pixels: a redraw here can come from an exposure).
            cpu.shown = shown;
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
                let mut d: Vec<PxRect> = Vec::new();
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
            under: &cpu.under,
            view: cpu.view.as_ref().zip(place),
            above: (!rects.is_empty()).then_some((&cpu.above[..], &rects[..])),
        };
        compose(&mut out, &src, &dirty);
        let mut damage: Vec<PxRect> = dirty
            .iter()
            .chain(&rects)
            .filter_map(|&r| intersect(r, window))
            .collect();
        // Rectangles inside others (the overlay inside the view) need no present of their own.
        let inside = |a: PxRect, b: PxRect| intersect(a, b) == Some(a);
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
        cpu.shown = Some(now);
        Ok((out, damage))
    }

    /// Forgets what the window's buffer holds (after a failed present): the next
    /// [`Compositor::compose_cpu`] redraws it all.
    pub fn forget_shown(&mut self) {
        if let Some(cpu) = self.cpu.as_mut() {
            cpu.shown = None;
        }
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
        let format = self.format;
        let Some(layers) = self.layers.as_mut() else {
            return (jobs, None);
        };
        let (under, _) = layers
            .under
            .texture(&self.device, format, &layers.over_layout, size);
        refresh(
            &mut layers.under,
            &mut self.egui,
            &self.device,
            &self.queue,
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
                    copy_rect(encoder, &under, [piece[0], piece[1]], frame, piece);
                }
                copy_rect(encoder, &view.texture, [0, 0], frame, r);
            }
            None => copy_rect(encoder, &under, [0, 0], frame, [0, 0, size[0], size[1]]),
        }
        let copied = target.is_some();
        let rects = touched_rects(above_jobs, ppp, size);
        let over = match rects.is_empty() {
            false => {
                let (above, bind_group) =
                    layers
                        .above
                        .texture(&self.device, format, &layers.over_layout, size);
                refresh(
                    &mut layers.above,
                    &mut self.egui,
                    &self.device,
                    &self.queue,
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

/// Renders `jobs` into `texture` (cleared to `fill`) unless `layer` already holds them, in a
/// submission of its own: egui's buffers hold one list of primitives at a time. Returns
/// whether it rendered.
#[allow(clippy::too_many_arguments)]
fn refresh(
    layer: &mut Layer,
    egui: &mut egui_wgpu::Renderer,
    device: &wgpu::Device,
    queue: &wgpu::Queue,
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
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some(layer.label),
    });
    let extra = egui.update_buffers(device, queue, &mut encoder, jobs, &screen);
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
    let mut rp = pass(&mut encoder, &view, wgpu::LoadOp::Clear(fill));
    egui.render(&mut rp, jobs, &screen);
    drop(rp);
    queue.submit(extra.into_iter().chain(std::iter::once(encoder.finish())));
    layer.key = Some(key);
    true
}

/// Reads `texture` (4 bytes a texel) back as little-endian `u32`s, row after row.
///
/// # Errors
/// When the device cannot map the read-back buffer.
fn read_layer(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
) -> Result<Vec<u32>, String> {
    let (w, h) = (texture.width(), texture.height());
    let row = w * 4;
    let padded =
        row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("inkshade ui layer read-back"),
        size: u64::from(padded) * u64::from(h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("inkshade ui layer read-back"),
    });
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(h),
            },
        },
        texture.size(),
    );
    queue.submit([encoder.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, .., move |r| {
        // The receiver outlives the poll below; a failed send only means nobody waits.
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| format!("reading the UI back: {e}"))?;
    match rx.try_recv() {
        Ok(Ok(())) => {}
        Ok(Err(e)) => return Err(format!("reading the UI back: {e}")),
        Err(e) => {
            return Err(format!(
                "reading the UI back: the map did not complete: {e}"
            ));
        }
    }
    let mut pixels = Vec::with_capacity(w as usize * h as usize);
    {
        let data = buffer
            .get_mapped_range(..)
            .map_err(|e| format!("reading the UI back: {e}"))?;
        for chunk in data.chunks(padded as usize).take(h as usize) {
            let texels = chunk.get(..row as usize).unwrap_or(chunk);
            pixels.extend(
                texels
                    .chunks_exact(4)
                    .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            );
        }
    }
    buffer.unmap();
    Ok(pixels)
}

/// Where egui's callback at `rect`, clipped to `clip`, puts the view in a `size` window.
fn view_place(rect: egui::Rect, clip: egui::Rect, ppp: f32, size: [u32; 2]) -> ViewPlace {
    let info = egui::PaintCallbackInfo {
        viewport: rect,
        clip_rect: clip,
        pixels_per_point: ppp,
        screen_size_px: size,
    };
    let v = info.viewport_in_pixels();
    let c = info.clip_rect_in_pixels();
    let clamp = |v: i32, max: u32| (v.max(0) as u32).min(max);
    let (x0, y0) = (clamp(c.left_px, size[0]), clamp(c.top_px, size[1]));
    let x1 = clamp(c.left_px.saturating_add(c.width_px), size[0]);
    let y1 = clamp(c.top_px.saturating_add(c.height_px), size[1]);
    ViewPlace {
        viewport: [v.left_px, v.top_px, v.width_px, v.height_px],
        clip: [x0, y0, x1.saturating_sub(x0), y1.saturating_sub(y0)],
    }
}

/// Where the 3D view can be copied into the frame for egui's callback at `rect` (clipped to
/// `clip`): its pixel rectangle `[x, y, w, h]` when it fits exactly (same format as `frame`,
/// same size as the callback's pixel viewport, inside the clip rectangle and the window);
/// otherwise `None`, and the callback draws it.
fn view_rect(
    frame: &wgpu::Texture,
    view: &ViewTexture,
    rect: egui::Rect,
    clip: egui::Rect,
    ppp: f32,
    size: [u32; 2],
) -> Option<[u32; 4]> {
    if view.texture.format() != frame.format() {
        return None;
    }
    let info = egui::PaintCallbackInfo {
        viewport: rect,
        clip_rect: clip,
        pixels_per_point: ppp,
        screen_size_px: size,
    };
    let v = info.viewport_in_pixels();
    let c = info.clip_rect_in_pixels();
    let inside = v.left_px >= c.left_px.max(0)
        && v.top_px >= c.top_px.max(0)
        && v.left_px + v.width_px <= (c.left_px + c.width_px).min(size[0] as i32)
        && v.top_px + v.height_px <= (c.top_px + c.height_px).min(size[1] as i32);
    (inside && v.width_px == view.width as i32 && v.height_px == view.height as i32).then_some([
        v.left_px as u32,
        v.top_px as u32,
        view.width,
        view.height,
    ])
}

/// The parts of a `size` window outside the rectangle `[x, y, w, h]` (which lies inside it):
/// the bands above and below it, and the pieces left and right of it, those not empty.
fn around(size: [u32; 2], [x, y, w, h]: [u32; 4]) -> Vec<[u32; 4]> {
    let (right, below) = (x + w, y + h);
    [
        [0, 0, size[0], y],
        [0, below, size[0], size[1].saturating_sub(below)],
        [0, y, x, h],
        [right, y, size[0].saturating_sub(right), h],
    ]
    .into_iter()
    .filter(|r| r[2] > 0 && r[3] > 0)
    .collect()
}

/// Copies the `[x, y, w, h]` rectangle of `from` (at `from_origin`) to the same size at
/// `[x, y]` of `to`.
fn copy_rect(
    encoder: &mut wgpu::CommandEncoder,
    from: &wgpu::Texture,
    from_origin: [u32; 2],
    to: &wgpu::Texture,
    [x, y, w, h]: [u32; 4],
) {
    encoder.copy_texture_to_texture(
        wgpu::TexelCopyTextureInfo {
            texture: from,
            mip_level: 0,
            origin: wgpu::Origin3d {
                x: from_origin[0],
                y: from_origin[1],
                z: 0,
            },
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyTextureInfo {
            texture: to,
            mip_level: 0,
            origin: wgpu::Origin3d { x, y, z: 0 },
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
}

/// A render pass into `target` that egui can draw in.
fn pass(
    encoder: &mut wgpu::CommandEncoder,
    target: &wgpu::TextureView,
    load: wgpu::LoadOp<wgpu::Color>,
) -> wgpu::RenderPass<'static> {
    encoder
        .begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("inkshade viewer ui"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load,
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        })
        .forget_lifetime()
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
        assert_eq!(rects, vec![[10, 5, 190, 25], [10, 170, 110, 20]]);
        // Overlapping vertically: one band, the union.
        let beside = Rect::from_min_max(pos2(250.0, 20.0), pos2(300.0, 40.0));
        let rects = touched_rects(
            &[quads(&[top, beside], screen(320.0, 200.0))],
            1.0,
            [320, 200],
        );
        assert_eq!(rects, vec![[10, 5, 290, 35]]);
        // Clipped to the clip rectangle, scaled by the pixels per point, rounded outward.
        let clip = Rect::from_min_max(pos2(0.0, 0.0), pos2(100.0, 100.0));
        let rects = touched_rects(&[quads(&[top], clip)], 1.5, [480, 300]);
        assert_eq!(rects, vec![[15, 7, 135, 38]]);
        // Outside the window: nothing.
        let away = Rect::from_min_max(pos2(400.0, 10.0), pos2(500.0, 20.0));
        assert!(touched_rects(&[quads(&[away], screen(600.0, 200.0))], 1.0, [320, 200]).is_empty());
        // Many bands merge into one.
        let many: Vec<Rect> = (0..40)
            .map(|i| Rect::from_min_size(pos2(0.0, i as f32 * 5.0), vec2(10.0, 2.0)))
            .collect();
        let rects = touched_rects(&[quads(&many, screen(320.0, 300.0))], 1.0, [320, 300]);
        assert_eq!(rects, vec![[0, 0, 10, 197]]);
    }

    #[test]
    fn around_a_rectangle_the_pieces_tile_the_rest_of_the_window() {
        let size = [40, 30];
        for r in [
            [10, 0, 30, 30],
            [5, 7, 20, 10],
            [0, 0, 40, 30],
            [0, 29, 1, 1],
            [39, 0, 1, 30],
        ] {
            let pieces = around(size, r);
            let mut hits = vec![0u8; 40 * 30];
            for [x, y, w, h] in pieces.iter().copied().chain(std::iter::once(r)) {
                assert!(x + w <= size[0] && y + h <= size[1], "{r:?}: {pieces:?}");
                for py in y..y + h {
                    for px in x..x + w {
                        hits[(py * 40 + px) as usize] += 1;
                    }
                }
            }
            assert!(hits.iter().all(|&n| n == 1), "{r:?}: {pieces:?}");
        }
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

    /// A device on any adapter, or `None` (with a message) where there is none.
    fn device() -> Option<(wgpu::Device, wgpu::Queue)> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends: inkshade_gpu::backends(inkshade_gpu::BackendChoice::Auto),
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            force_fallback_adapter: false,
            ..Default::default()
        }));
        let Ok(adapter) = adapter else {
            eprintln!("SKIPPED: no wgpu adapter (install mesa-vulkan-drivers for lavapipe)");
            return None;
        };
        pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).ok()
    }

    const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Bgra8Unorm;
    const W: u32 = 320;
    const H: u32 = 200;

    /// One egui frame: a panel with a slider at `value`, the view's callback, and an overlay
    /// of text on a translucent box.
    fn ui_frame(
        ctx: &egui::Context,
        value: f32,
    ) -> (Vec<egui::ClippedPrimitive>, egui::TexturesDelta, f32) {
        let raw = egui::RawInput {
            screen_rect: Some(screen(W as f32, H as f32)),
            ..Default::default()
        };
        let mut v = value;
        let out = ctx.run_ui(raw, |ui| {
            egui::Panel::left("panel")
                .frame(egui::Frame::side_top_panel(ui.style()).fill(Color32::TRANSPARENT))
                .default_size(120.0)
                .show(ui, |ui| {
                    ui.heading("panel");
                    ui.add(egui::Slider::new(&mut v, 0.0..=1.0).text("t_h"));
                    ui.label("some text");
                });
            egui::CentralPanel::no_frame().show(ui, |ui| {
                let rect = ui.available_rect_before_wrap();
                let painter = ui.painter_at(rect);
                painter.add(egui_wgpu::Callback::new_paint_callback(rect, ViewCallback));
                let pos = rect.min + vec2(6.0, 6.0);
                let galley = painter.layout_no_wrap(
                    "25.0 fps".to_owned(),
                    egui::FontId::monospace(12.0),
                    Color32::WHITE,
                );
                painter.rect_filled(
                    Rect::from_min_size(pos, galley.size()).expand(4.0),
                    3.0,
                    Color32::from_black_alpha(150),
                );
                painter.galley(pos, galley, Color32::WHITE);
            });
        });
        let ppp = out.pixels_per_point;
        (ctx.tessellate(out.shapes, ppp), out.textures_delta, ppp)
    }

    /// The view's size in pixels in `jobs`.
    fn view_size(jobs: &[egui::ClippedPrimitive], ppp: f32) -> (u32, u32) {
        let cb = jobs
            .iter()
            .find_map(|j| match &j.primitive {
                Primitive::Callback(c) => Some(c.rect),
                Primitive::Mesh(_) => None,
            })
            .expect("the frame has the view's callback");
        let v = egui::PaintCallbackInfo {
            viewport: cb,
            clip_rect: cb,
            pixels_per_point: ppp,
            screen_size_px: [W, H],
        }
        .viewport_in_pixels();
        (v.width_px as u32, v.height_px as u32)
    }

    /// A view image with a pattern that shows any shift or swap of channels.
    fn pattern(w: u32, h: u32, seed: u8) -> Image {
        let mut rgba8 = Vec::with_capacity((w * h * 4) as usize);
        for y in 0..h {
            for x in 0..w {
                rgba8.extend_from_slice(&[
                    (x as u8).wrapping_mul(3).wrapping_add(seed),
                    (y as u8).wrapping_mul(5),
                    seed.wrapping_sub(x as u8 ^ y as u8),
                    255,
                ]);
            }
        }
        Image {
            width: w,
            height: h,
            rgba8,
        }
    }

    fn target(device: &wgpu::Device) -> wgpu::Texture {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some("test frame"),
            size: wgpu::Extent3d {
                width: W,
                height: H,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_DST
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        })
    }

    /// The texture's bytes, row after row (through the software path's [`read_layer`]).
    fn read(device: &wgpu::Device, queue: &wgpu::Queue, texture: &wgpu::Texture) -> Vec<u8> {
        read_layer(device, queue, texture)
            .expect("the frame reads back")
            .iter()
            .flat_map(|p| p.to_le_bytes())
            .collect()
    }

    /// Runs `f` with a copy of `textures` applied to `comp` (and whether any changed), then
    /// frees what the delta frees, as one window frame does.
    fn with_textures<R>(
        comp: &mut Compositor,
        textures: &egui::TexturesDelta,
        f: impl FnOnce(&mut Compositor, bool) -> R,
    ) -> R {
        let mut t = textures.clone();
        let changed = comp.update_textures(&mut t);
        let r = f(comp, changed);
        comp.free_textures(&mut t);
        r
    }

    /// Draws `jobs` with `comp` into a fresh target and reads it back.
    fn draw(
        comp: &mut Compositor,
        jobs: &[egui::ClippedPrimitive],
        textures: &egui::TexturesDelta,
        ppp: f32,
    ) -> Vec<u8> {
        with_textures(comp, textures, |comp, changed| {
            let frame = target(comp.device());
            let fill = clear_color(Color32::from_gray(27), false);
            comp.draw(&frame, jobs, ppp, fill, changed);
            read(comp.device(), comp.queue(), &frame)
        })
    }

    /// The largest difference of any byte, and how many pixels differ at all.
    fn compare(a: &[u8], b: &[u8]) -> (u8, usize) {
        let max = a
            .iter()
            .zip(b)
            .map(|(x, y)| x.abs_diff(*y))
            .max()
            .unwrap_or(0);
        let pixels = a.chunks(4).zip(b.chunks(4)).filter(|(p, q)| p != q).count();
        (max, pixels)
    }

    /// The software path's `0x00RRGGBB` pixels as the BGRA bytes [`read`] gives.
    fn soft_bytes(pixels: &[u32]) -> Vec<u8> {
        pixels
            .iter()
            .flat_map(|p| {
                let [b, g, r, _] = p.to_le_bytes();
                [b, g, r, 255]
            })
            .collect()
    }

    /// One frame of the software path into `window`; `kept`: the buffer still holds the
    /// last frame. Returns the rectangles to present.
    fn soft_draw(
        comp: &mut Compositor,
        jobs: &[egui::ClippedPrimitive],
        textures: &egui::TexturesDelta,
        ppp: f32,
        window: &mut [u32],
        kept: bool,
    ) -> Vec<[u32; 4]> {
        with_textures(comp, textures, |comp, changed| {
            let fill = clear_color(Color32::from_gray(27), false);
            comp.compose_cpu(jobs, ppp, fill, changed, [W, H], || Ok((window, kept)))
                .expect("the software path composes")
                .1
        })
    }

    #[test]
    fn the_software_path_shows_what_the_fast_path_shows() {
        let Some((device, queue)) = device() else {
            return;
        };
        let mut fast = Compositor::new(device.clone(), queue.clone(), FORMAT, true);
        let mut soft = Compositor::new_cpu(device, queue);
        let ctx = egui::Context::default();
        let (_, mut atlas, _) = ui_frame(&ctx, 0.3);
        for comp in [&mut fast, &mut soft] {
            with_textures(comp, &atlas, |_, _| ());
        }
        atlas.clear();
        let (jobs, mut textures, ppp) = ui_frame(&ctx, 0.3);
        let (vw, vh) = view_size(&jobs, ppp);
        let mut window = vec![0u32; (W * H) as usize];
        let whole = vec![[0, 0, W, H]];
        let same = |fast: &mut Compositor,
                    window: &[u32],
                    jobs: &[egui::ClippedPrimitive],
                    textures: &egui::TexturesDelta,
                    what: &str| {
            let want = draw(fast, jobs, textures, ppp);
            let (max, pixels) = compare(&soft_bytes(window), &want);
            // The GPU's blender may round the overlay's blend one step differently.
            assert!(
                max <= 2,
                "{what}: bytes differ by up to {max} ({pixels} pixels)"
            );
        };

        for comp in [&mut fast, &mut soft] {
            comp.upload_view(pattern(vw, vh, 0));
        }
        let damage = soft_draw(&mut soft, &jobs, &textures, ppp, &mut window, false);
        assert_eq!(damage, whole, "the first frame is drawn whole");
        same(&mut fast, &window, &jobs, &textures, "first frame");
        textures.clear();

        // Nothing changed: nothing is composed, and it is all presented again.
        let none = egui::TexturesDelta::default();
        let first = window.clone();
        window[0] = 0x00ab_cdef;
        let damage = soft_draw(&mut soft, &jobs, &none, ppp, &mut window, true);
        assert_eq!((damage, window[0]), (whole.clone(), 0x00ab_cdef));
        window[0] = first[0];

        // A new view redraws the view's rectangle only (the overlay lies inside it).
        for comp in [&mut fast, &mut soft] {
            comp.upload_view(pattern(vw, vh, 90));
        }
        let damage = soft_draw(&mut soft, &jobs, &none, ppp, &mut window, true);
        let area: u32 = damage.iter().map(|r| r[2] * r[3]).sum();
        assert!(
            damage.iter().all(|r| r[0] >= W - vw) && area <= vw * vh,
            "damage {damage:?} for a {vw}x{vh} view"
        );
        same(&mut fast, &window, &jobs, &none, "new view");

        // A buffer that lost its contents is drawn whole again.
        window.fill(0);
        let damage = soft_draw(&mut soft, &jobs, &none, ppp, &mut window, false);
        assert_eq!(damage, whole);
        same(&mut fast, &window, &jobs, &none, "lost buffer");

        // A changed panel redraws everything.
        let (jobs, mut textures, _) = ui_frame(&ctx, 0.9);
        let damage = soft_draw(&mut soft, &jobs, &textures, ppp, &mut window, true);
        assert_eq!(damage, whole);
        same(&mut fast, &window, &jobs, &textures, "moved slider");
        textures.clear();

        // A view of another size (a resize in flight) is scaled as the callback scales it.
        for comp in [&mut fast, &mut soft] {
            comp.upload_view(pattern(vw / 2, vh / 2, 7));
        }
        soft_draw(&mut soft, &jobs, &none, ppp, &mut window, true);
        same(&mut fast, &window, &jobs, &none, "small view");
    }

    #[test]
    fn the_fast_path_shows_what_egui_would_draw() {
        let Some((device, queue)) = device() else {
            return;
        };
        let mut fast = Compositor::new(device.clone(), queue.clone(), FORMAT, true);
        let mut full = Compositor::new(device, queue, FORMAT, false);
        assert!(fast.fast() && !full.fast());
        let ctx = egui::Context::default();
        // The first frame lays the panel out and brings the font atlas; both take it.
        let (_, mut atlas, _) = ui_frame(&ctx, 0.3);
        for comp in [&mut fast, &mut full] {
            with_textures(comp, &atlas, |_, _| ());
        }
        // Both took copies; egui asserts (in debug builds) that no delta is dropped unapplied.
        atlas.clear();
        let (jobs, mut textures, ppp) = ui_frame(&ctx, 0.3);
        let (vw, vh) = view_size(&jobs, ppp);
        assert!(vw > 100 && vh == H, "view {vw}x{vh}");
        let check = |fast: &mut Compositor,
                     full: &mut Compositor,
                     jobs: &[egui::ClippedPrimitive],
                     textures: &egui::TexturesDelta,
                     what: &str| {
            let a = draw(fast, jobs, textures, ppp);
            let b = draw(full, jobs, textures, ppp);
            let (max, pixels) = compare(&a, &b);
            // Blending egui's overlay into a transparent layer first rounds differently.
            assert!(
                max <= 2,
                "{what}: bytes differ by up to {max} ({pixels} pixels)"
            );
            a
        };
        for comp in [&mut fast, &mut full] {
            comp.upload_view(pattern(vw, vh, 0));
        }
        let first = check(&mut fast, &mut full, &jobs, &textures, "first frame");
        textures.clear();
        // The cached layers are reused, and a new view shows through them.
        for comp in [&mut fast, &mut full] {
            comp.upload_view(pattern(vw, vh, 90));
        }
        let second = check(
            &mut fast,
            &mut full,
            &jobs,
            &egui::TexturesDelta::default(),
            "new view",
        );
        assert!(compare(&first, &second).1 > 1000, "the view did not change");
        // A changed panel refreshes the layer beneath the view.
        let (jobs, mut textures, _) = ui_frame(&ctx, 0.9);
        let third = check(&mut fast, &mut full, &jobs, &textures, "moved slider");
        textures.clear();
        assert!(compare(&second, &third).1 > 10, "the slider did not move");
        // A view of another size (a resize in flight) is drawn by the callback instead.
        for comp in [&mut fast, &mut full] {
            comp.upload_view(pattern(vw / 2, vh / 2, 7));
        }
        check(
            &mut fast,
            &mut full,
            &jobs,
            &egui::TexturesDelta::default(),
            "small view",
        );
    }
}
