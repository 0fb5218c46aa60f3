//! The window's own wgpu device: the surface, egui's renderer, and the texture that shows the
//! 3D view.
//!
//! The 3D view comes from [`inkshade_gpu::Renderer`] on the render thread, with its own device,
//! as a read-back sRGB image, and is uploaded here into an `Rgba8Unorm` texture. Two devices
//! keep the renderer untouched and let the render thread work while this thread draws the UI;
//! on the software adapters (lavapipe, llvmpipe) "GPU memory" is host memory, so the read-back
//! is a memory copy. The same path works on Vulkan and GL (whose surfaces cannot be copied
//! from, so nothing here reads the swapchain).
//!
//! The texture is drawn inside egui's pass by a paint callback ([`ViewCallback`]) with its own
//! branch-free pipeline (`shaders/view_blit.wgsl`), not as an egui image: egui's shader costs
//! a software rasterizer several times more per pixel (see the shader's header).

use std::sync::Arc;

use inkshade_gpu::{BackendChoice, Image};
use winit::event_loop::ActiveEventLoop;
use winit::window::Window;

use crate::error::ViewerError;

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
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("inkshade view blit"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shaders/view_blit.wgsl").into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("inkshade view blit"),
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
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("inkshade view blit"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let constants = [("DECODE_SRGB", if format.is_srgb() { 1.0 } else { 0.0 })];
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("inkshade view blit"),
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
                    constants: &constants,
                    ..Default::default()
                },
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            multiview_mask: None,
            cache: None,
        });
        ViewBlit {
            pipeline,
            layout,
            bind_group: None,
        }
    }
}

/// The clear value that shows as `fill` on a target of this kind: sRGB targets take linear
/// values (the hardware encodes them), the others take the bytes' gamma values as they are.
fn clear_color(fill: egui::Color32, srgb_target: bool) -> wgpu::Color {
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

/// Surface, device and egui renderer of the window.
pub(crate) struct Gfx {
    /// The window (shared with the surface).
    pub window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    device: wgpu::Device,
    queue: wgpu::Queue,
    config: wgpu::SurfaceConfiguration,
    egui: egui_wgpu::Renderer,
    view: Option<ViewTexture>,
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
            let config = wgpu::SurfaceConfiguration {
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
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
            let mut egui =
                egui_wgpu::Renderer::new(&device, format, egui_wgpu::RendererOptions::default());
            egui.callback_resources
                .insert(ViewBlit::new(&device, format));
            return Ok(Gfx {
                window,
                surface,
                device,
                queue,
                config,
                egui,
                view: None,
                adapter: format!(
                    "{} ({:?}, {:?}, {:?})",
                    info.name, info.backend, format, present_mode
                ),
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
        self.device.limits().max_texture_dimension_2d as usize
    }

    /// Follows a window resize.
    pub fn resize(&mut self, width: u32, height: u32) {
        if width == 0 || height == 0 {
            return;
        }
        self.config.width = width;
        self.config.height = height;
        self.surface.configure(&self.device, &self.config);
    }

    /// Whether a 3D frame has been uploaded ([`ViewCallback`] draws the latest).
    pub fn has_view(&self) -> bool {
        self.view.is_some()
    }

    /// Uploads a 3D frame, (re)creating the texture when the size changed. A malformed image
    /// is ignored (the previous frame stays on show).
    pub fn upload_view(&mut self, image: &Image) {
        let (w, h) = (image.width, image.height);
        if w == 0 || h == 0 || image.rgba8.len() != w as usize * h as usize * 4 {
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
                format: wgpu::TextureFormat::Rgba8Unorm,
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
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
        self.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &v.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            &image.rgba8,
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

    /// Draws egui's output and presents it.
    ///
    /// # Errors
    /// A message when the surface is lost for good (it is reconfigured and retried once).
    pub fn paint(
        &mut self,
        ctx: &egui::Context,
        shapes: Vec<egui::epaint::ClippedShape>,
        mut textures: egui::TexturesDelta,
        ppp: f32,
    ) -> Result<(), String> {
        let jobs = ctx.tessellate(shapes, ppp);
        // Texture deltas must always be applied (egui asserts on dropped deltas).
        for (id, deltas) in textures.set.drain() {
            for delta in &deltas {
                self.egui
                    .update_texture(&self.device, &self.queue, id, delta);
            }
        }
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f)
            | wgpu::CurrentSurfaceTexture::Suboptimal(f) => Some(f),
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.device, &self.config);
                match self.surface.get_current_texture() {
                    wgpu::CurrentSurfaceTexture::Success(f)
                    | wgpu::CurrentSurfaceTexture::Suboptimal(f) => Some(f),
                    _ => None,
                }
            }
            _ => None,
        };
        let result = match frame {
            None => Ok(()),
            Some(frame) => {
                let target = frame
                    .texture
                    .create_view(&wgpu::TextureViewDescriptor::default());
                let screen = egui_wgpu::ScreenDescriptor {
                    size_in_pixels: [self.config.width, self.config.height],
                    pixels_per_point: ppp,
                };
                let mut encoder =
                    self.device
                        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                            label: Some("inkshade viewer ui"),
                        });
                let extra = self.egui.update_buffers(
                    &self.device,
                    &self.queue,
                    &mut encoder,
                    &jobs,
                    &screen,
                );
                {
                    let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                        label: Some("inkshade viewer ui"),
                        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                            view: &target,
                            depth_slice: None,
                            resolve_target: None,
                            ops: wgpu::Operations {
                                load: wgpu::LoadOp::Clear(clear_color(
                                    ctx.global_style().visuals.panel_fill,
                                    self.config.format.is_srgb(),
                                )),
                                store: wgpu::StoreOp::Store,
                            },
                        })],
                        depth_stencil_attachment: None,
                        timestamp_writes: None,
                        occlusion_query_set: None,
                        multiview_mask: None,
                    });
                    let mut pass = pass.forget_lifetime();
                    self.egui.render(&mut pass, &jobs, &screen);
                }
                self.queue
                    .submit(extra.into_iter().chain(std::iter::once(encoder.finish())));
                self.window.pre_present_notify();
                self.queue.present(frame);
                Ok(())
            }
        };
        for id in textures.free.drain() {
            self.egui.free_texture(&id);
        }
        result
    }
}
