//! The offscreen renderer: adapter selection, pipelines, render targets, the frame's render pass
//! and readback.

use std::collections::HashMap;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use inkshade_core::camera::Camera;
use inkshade_core::illum::{
    AaMode, Evaluate, MAX_BANDS, ShadingModel, ShadingParams, SpecularModel,
};
use inkshade_core::mesh::Mesh;
use serde::{Deserialize, Serialize};

use crate::clusters::{self, EyeSide, Facing};
use crate::error::GpuError;
use crate::gpu_mesh::{self, GpuMesh, UploadContext, VERTEX_ATTRIBUTES, Vertex};
use crate::strokes::{StrokeDepth, StrokeLayer};
use inkshade_core::color::{linear_to_srgb, srgb_to_linear};
use inkshade_core::stroke::StrokeMesh;

/// Format of the colour target: sRGB, so the shaders' linear output is encoded on write.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// Format of the depth buffer (depth 0 near, 1 far; compare `Less`).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Samples per pixel when MSAA is on and the adapter supports it.
const MSAA_SAMPLES: u32 = 4;

/// Which wgpu backend to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BackendChoice {
    /// The best available: `WGPU_BACKEND` if set, else every backend, preferring a real GPU,
    /// then lavapipe (Vulkan), then llvmpipe (OpenGL). Default.
    #[default]
    Auto,
    /// Vulkan only (a GPU driver or lavapipe).
    Vulkan,
    /// OpenGL (ES) only, through EGL (a GPU driver or llvmpipe).
    Gl,
}

/// How to create a [`Renderer`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct GpuOptions {
    /// The backend; `None` means [`BackendChoice::Auto`]. An explicit Vulkan or GL choice wins
    /// over the `WGPU_BACKEND` environment variable. Default: `None`.
    pub backend: Option<BackendChoice>,
}

/// What one frame should look like.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameOptions {
    /// Image width in pixels (1 to the device's `max_texture_dimension_2d`). Default: 512.
    pub width: u32,
    /// Image height in pixels (1 to the device's `max_texture_dimension_2d`). Default: 512.
    pub height: u32,
    /// Background as linear RGBA with straight (not premultiplied) alpha; alpha 0 gives a
    /// transparent background. Default: opaque white `[1, 1, 1, 1]`.
    pub background: [f32; 4],
    /// Whether the mesh's colour is drawn. `false` writes only its depth, so overlays (lines)
    /// are still hidden by the surface but the image shows the background. Default: true.
    pub surface: bool,
}

impl Default for FrameOptions {
    fn default() -> Self {
        Self {
            width: 512,
            height: 512,
            background: [1.0; 4],
            surface: true,
        }
    }
}

/// A rendered image.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` bytes, rows from the top, sRGB-encoded RGBA8 with straight alpha.
    pub rgba8: Vec<u8>,
}

impl Image {
    /// The RGBA of pixel `(x, y)` (`x` right, `y` down), or `None` outside the image.
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 4]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = (y as usize * self.width as usize + x as usize) * 4;
        let p = self.rgba8.get(i..i + 4)?;
        Some([p[0], p[1], p[2], p[3]])
    }
}

/// Wall-clock time of the stages of the last frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameTimings {
    /// Uniform writes and render-target (re)allocation, and `cull`.
    pub upload: Duration,
    /// Choosing the triangles to send (part of `upload`): which clusters face the eye, the
    /// per-triangle facing and pixel-coverage tests, and the copy of the indices that remain.
    pub cull: Duration,
    /// Encoding, submitting and waiting for the frame's passes and the copy of the image into
    /// the readback buffer (one submission).
    pub render: Duration,
    /// Reading the mapped image out: un-padding the rows and un-premultiplying.
    pub readback: Duration,
}

impl FrameTimings {
    /// The sum of the stages.
    pub fn total(&self) -> Duration {
        self.upload + self.render + self.readback
    }
}

/// What an [`Overlay`] gets to record its passes after the mesh pass.
pub struct OverlayContext<'a> {
    /// The renderer's device.
    pub device: &'a wgpu::Device,
    /// The renderer's queue.
    pub queue: &'a wgpu::Queue,
    /// Format of `color_view` ([`COLOR_FORMAT`]).
    pub color_format: wgpu::TextureFormat,
    /// Format of `depth_view` ([`DEPTH_FORMAT`]).
    pub depth_format: wgpu::TextureFormat,
    /// Samples per pixel of the mesh pass, and so of `depth_view` (1 or 4).
    pub sample_count: u32,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// The frame's camera.
    pub camera: &'a Camera,
    /// The single-sample colour image (MSAA already resolved), holding the shaded mesh; load it
    /// (`LoadOp::Load`) to draw over it. It is what gets read back.
    pub color_view: &'a wgpu::TextureView,
    /// The scene depth the mesh wrote (depth 0 near, 1 far), `sample_count` samples, bindable
    /// as `texture_depth_2d` (or `texture_depth_multisampled_2d` when `sample_count > 1`). On
    /// the GL backend, frames with an overlay are single-sampled so that this stays bindable.
    pub depth_view: &'a wgpu::TextureView,
    /// Layout of the frame uniform bind group (group 0 of mesh.wgsl).
    pub frame_layout: &'a wgpu::BindGroupLayout,
    /// The frame uniform bind group (view-projection, view, light), usable as group 0.
    pub frame_bind_group: &'a wgpu::BindGroup,
}

/// Extra passes after the mesh pass, in the same command encoder and before the readback: the
/// hook for the stroke layer.
pub trait Overlay {
    /// Records this overlay's passes into `encoder`; they run after the mesh pass and before
    /// the image is copied out.
    ///
    /// # Errors
    /// Whatever the overlay cannot prepare; the frame is abandoned with that error.
    fn encode(
        &mut self,
        ctx: &OverlayContext<'_>,
        encoder: &mut wgpu::CommandEncoder,
    ) -> Result<(), GpuError>;
}

/// The stroke layer as an [`Overlay`]: its stroke and composite passes after the mesh pass.
struct StrokeOverlay<'a> {
    layer: StrokeLayer,
    strokes: &'a StrokeMesh,
    depth: StrokeDepth,
}

impl Overlay for StrokeOverlay<'_> {
    fn encode(
        &mut self,
        ctx: &OverlayContext<'_>,
        encoder: &mut wgpu::CommandEncoder,
    ) -> Result<(), GpuError> {
        self.layer.encode(
            ctx.device,
            ctx.queue,
            encoder,
            self.strokes,
            self.depth,
            ctx.depth_view,
            ctx.sample_count,
            ctx.color_view,
            (ctx.width, ctx.height),
        );
        Ok(())
    }
}

/// The frame uniform (`Frame` in mesh.wgsl), 416 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct FrameUniform {
    view_proj: [[f32; 4]; 4],
    view: [[f32; 4]; 4],
    light: [f32; 4],
    ambient_light: [f32; 4],
    diffuse_light: [f32; 4],
    specular: [f32; 4],
    ambient_mat: [f32; 4],
    diffuse_mat: [f32; 4],
    rim: [f32; 4],
    thresholds: [f32; 4],
    mode: [u32; 4],
    mode2: [u32; 4],
    bands: [[f32; 4]; MAX_BANDS],
}

impl FrameUniform {
    fn new(camera: &Camera, p: &ShadingParams) -> Self {
        let v3 = |v: glam::Vec3, w: f32| [v.x, v.y, v.z, w];
        let over = |o: Option<glam::Vec3>| match o {
            Some(c) => v3(c, 1.0),
            None => [0.0; 4],
        };
        let mut bands = [[0.0f32; 4]; MAX_BANDS];
        let effective = p.effective_bands();
        for (slot, b) in bands.iter_mut().zip(&effective) {
            *slot = v3(b.color, b.threshold);
        }
        let spec_mode = if !p.specular_enabled {
            0
        } else {
            match p.specular {
                SpecularModel::Paper => 1,
                SpecularModel::Phong => 2,
                SpecularModel::Blinn => 3,
            }
        };
        let (rim, rim_mode) = match &p.rim {
            Some(r) => (v3(r.color, r.threshold), if r.lit_only { 2 } else { 1 }),
            None => ([0.0; 4], 0),
        };
        FrameUniform {
            view_proj: camera.view_proj().to_cols_array_2d(),
            view: camera.view.to_cols_array_2d(),
            light: v3(camera.light_view(p), 0.0),
            ambient_light: v3(p.ambient_light, 0.0),
            diffuse_light: v3(p.diffuse_light, 0.0),
            specular: v3(p.specular_light * p.specular_material, p.shininess),
            ambient_mat: over(p.ambient_material),
            diffuse_mat: over(p.diffuse_material),
            rim,
            thresholds: [p.specular_threshold, 0.0, 0.0, 0.0],
            mode: [
                match p.shading {
                    ShadingModel::Phong => 0,
                    ShadingModel::Toon => 1,
                },
                spec_mode,
                u32::from(p.aa.analytic()),
                effective.len().min(MAX_BANDS) as u32,
            ],
            mode2: [u32::from(camera.ortho), rim_mode, 0, 0],
            bands,
        }
    }
}

/// Render targets and the readback buffer for one size and sample count, reused across frames.
struct Targets {
    width: u32,
    height: u32,
    samples: u32,
    /// Single-sample colour image that is copied out (the MSAA resolve target).
    color: wgpu::Texture,
    color_view: wgpu::TextureView,
    msaa_view: Option<wgpu::TextureView>,
    depth_view: wgpu::TextureView,
    readback: wgpu::Buffer,
    padded_row: u32,
}

/// The override constants of mesh.wgsl: the switches of the illumination model that select
/// code paths. Each combination is its own pipeline, so the shader carries no unused path.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct ShaderSpec {
    toon: bool,
    /// 0 off, 1 paper L.v, 2 Phong R.v, 3 Blinn n.H.
    specular: u32,
    analytic_aa: bool,
    bands: u32,
    /// 0 off, 1 everywhere, 2 lit side only.
    rim: u32,
    ortho: bool,
    textured: bool,
}

impl ShaderSpec {
    /// The switches of a frame's uniform (`mode`, `mode2`) for a draw with or without texture.
    fn new(uniform: &FrameUniform, textured: bool) -> Self {
        ShaderSpec {
            toon: uniform.mode[0] == 1,
            specular: uniform.mode[1],
            analytic_aa: uniform.mode[2] == 1,
            bands: uniform.mode[3],
            rim: uniform.mode2[1],
            ortho: uniform.mode2[0] == 1,
            textured,
        }
    }

    /// The values of mesh.wgsl's override constants.
    fn constants(&self) -> [(&'static str, f64); 7] {
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        [
            ("TOON", flag(self.toon)),
            ("SPECULAR_MODE", f64::from(self.specular)),
            ("ANALYTIC_AA", flag(self.analytic_aa)),
            ("BAND_COUNT", f64::from(self.bands)),
            ("RIM_MODE", f64::from(self.rim)),
            ("ORTHO", flag(self.ortho)),
            ("TEXTURED", flag(self.textured)),
        ]
    }
}

/// What kind of frame [`Renderer::warm_up`] prepares for, besides the shading parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WarmUp {
    /// Orthographic camera. Default: false.
    pub ortho: bool,
    /// The mesh's material has a texture. Default: false.
    pub textured: bool,
    /// The mesh is declared closed ([`GpuMesh::set_closed`]). Default: false.
    pub closed: bool,
    /// Strokes are drawn over the surface. Default: false.
    pub strokes: bool,
    /// The surface is shaded ([`FrameOptions::surface`]). Default: true.
    pub surface: bool,
}

impl Default for WarmUp {
    fn default() -> Self {
        WarmUp {
            ortho: false,
            textured: false,
            closed: false,
            strokes: false,
            surface: true,
        }
    }
}

/// Which faces a pipeline culls.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Cull {
    Off,
    Back,
    /// Draws only back faces: the redraw inside the rectangle where a hole may show them.
    Front,
}

/// Cache key of a render pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct PipelineKey {
    samples: u32,
    evaluate: Evaluate,
    /// Colour writes on (false: depth only).
    surface: bool,
    /// Which faces are culled (see [`GpuMesh::set_closed`] and [`GpuMesh::set_hole_caps`]).
    cull: Cull,
    /// Per-pixel shading of a draw without texture or vertex colours: the entry points that
    /// interpolate only the normal and position (`vs_pixel_plain`, `fs_pixel_plain`).
    plain: bool,
    spec: ShaderSpec,
}

/// The offscreen renderer: one wgpu device, its pipelines, and reusable targets.
pub struct Renderer {
    adapter: wgpu::Adapter,
    device: wgpu::Device,
    queue: wgpu::Queue,
    shader: wgpu::ShaderModule,
    frame_layout: wgpu::BindGroupLayout,
    material_layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    pipelines: HashMap<PipelineKey, wgpu::RenderPipeline>,
    frame_buffer: wgpu::Buffer,
    frame_bind_group: wgpu::BindGroup,
    sampler: wgpu::Sampler,
    white: wgpu::TextureView,
    msaa_supported: bool,
    /// The GL backend: there (wgpu 30 on llvmpipe, Mesa 22.3) a multisampled depth target
    /// that is also bindable as a texture leaves the resolved image black, so MSAA depth is not
    /// made sampleable and frames with an overlay render single-sampled.
    gl: bool,
    targets: Option<Targets>,
    /// The stroke layer's pipelines and buffers, made on the first frame with strokes.
    stroke_layer: Option<StrokeLayer>,
    init_time: Duration,
    last_timings: FrameTimings,
    /// Samples per pixel of the last frame (1 or `MSAA_SAMPLES`).
    last_samples: u32,
    /// Whether the last frame culled back faces.
    last_culled: bool,
    /// The rectangles where the last frame drew back faces again (see
    /// `inkshade_core::topology::HoleCaps`).
    last_redraw: Vec<[u32; 4]>,
    /// Triangles the last frame sent to the GPU: in the main draw, and in the redraw.
    last_drawn: [usize; 2],
    /// The indices a culled frame sends (see [`Renderer::frame`]), kept for its capacity.
    culled: Vec<u32>,
    /// The GPU buffer they are copied into, and its size in bytes.
    culled_buffer: Option<(wgpu::Buffer, u64)>,
    /// The projected vertices of the last culled frame (see [`clusters::Coverage`]).
    coverage: clusters::Coverage,
    /// Whether single-sampled culled frames leave out triangles that cover no pixel centre:
    /// on by default on a software rasterizer (see [`Renderer::set_coverage_culling`]).
    coverage_culling: bool,
}

/// The wgpu backends a [`BackendChoice`] allows (`Auto`: `WGPU_BACKEND` if set, else all).
pub fn backends(choice: BackendChoice) -> wgpu::Backends {
    match choice {
        BackendChoice::Vulkan => wgpu::Backends::VULKAN,
        BackendChoice::Gl => wgpu::Backends::GL,
        BackendChoice::Auto => wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all()),
    }
}

/// Sort key of an adapter, lower first: real GPUs first, then software; Vulkan before GL within
/// a kind. The renderer and the viewer's window pick adapters in this order.
pub fn adapter_rank(info: &wgpu::AdapterInfo) -> (u8, u8) {
    let kind = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    };
    // Mesa's GL software rasterizer reports itself as "llvmpipe" but may not say Cpu.
    let kind = if info.name.to_lowercase().contains("llvmpipe") {
        kind.max(3)
    } else {
        kind
    };
    let backend = match info.backend {
        wgpu::Backend::Vulkan => 0,
        wgpu::Backend::Metal | wgpu::Backend::Dx12 => 1,
        wgpu::Backend::Gl => 2,
        _ => 3,
    };
    (kind, backend)
}

fn describe(info: &wgpu::AdapterInfo) -> String {
    format!(
        "{} ({:?}, {:?}, driver {} {})",
        info.name, info.backend, info.device_type, info.driver, info.driver_info
    )
}

fn device_error(stage: &'static str, e: wgpu::Error) -> GpuError {
    // `Display` says only "Validation Error"; the description has the details.
    let message = match e {
        wgpu::Error::Validation { description, .. } => description,
        wgpu::Error::Internal { description, .. } => description,
        wgpu::Error::OutOfMemory { .. } => {
            "out of GPU memory; render a smaller image or a smaller mesh".to_owned()
        }
    };
    GpuError::Device { stage, message }
}

impl Renderer {
    /// Creates the instance, picks an adapter (real GPU, then lavapipe, then llvmpipe) and opens
    /// a device on it.
    ///
    /// # Errors
    /// [`GpuError::NoAdapter`] when no adapter exists or none opens a device; its message says
    /// which packages to install.
    pub fn new(options: &GpuOptions) -> Result<Self, GpuError> {
        let start = Instant::now();
        let backends = backends(options.backend.unwrap_or_default());
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends = backends;
        let instance = wgpu::Instance::new(desc);
        let mut adapters = pollster::block_on(instance.enumerate_adapters(backends));
        adapters.sort_by_key(|a| adapter_rank(&a.get_info()));
        let mut tried = Vec::new();
        for adapter in adapters {
            let info = adapter.get_info();
            let opened = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
                label: Some("inkshade"),
                required_features: wgpu::Features::empty(),
                required_limits: adapter.limits(),
                memory_hints: wgpu::MemoryHints::Performance,
                ..Default::default()
            }));
            match opened {
                Ok((device, queue)) => {
                    return Ok(Self::with_device(adapter, device, queue, start));
                }
                Err(e) => tried.push(format!("{}: {e}", describe(&info))),
            }
        }
        Err(GpuError::NoAdapter {
            backends: format!("{backends:?}"),
            tried: if tried.is_empty() {
                "none found".to_owned()
            } else {
                tried.join("; ")
            },
        })
    }

    fn with_device(
        adapter: wgpu::Adapter,
        device: wgpu::Device,
        queue: wgpu::Queue,
        start: Instant,
    ) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("mesh.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shaders/mesh.wgsl").into()),
        });
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("inkshade frame layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(
                        std::mem::size_of::<FrameUniform>() as u64
                    ),
                },
                count: None,
            }],
        });
        let material_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("inkshade material layout"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("inkshade mesh pipeline layout"),
            bind_group_layouts: &[Some(&frame_layout), Some(&material_layout)],
            immediate_size: 0,
        });
        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("inkshade frame uniform"),
            size: std::mem::size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let frame_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("inkshade frame bind group"),
            layout: &frame_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: frame_buffer.as_entire_binding(),
            }],
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("inkshade texture sampler"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            // Textures carry a full mip chain (gpu_mesh::mip_chain): trilinear minification,
            // so a texture seen small does not sparkle.
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        let white = wgpu::util::DeviceExt::create_texture_with_data(
            &device,
            &queue,
            &wgpu::TextureDescriptor {
                label: Some("inkshade white texture"),
                size: wgpu::Extent3d {
                    width: 1,
                    height: 1,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba8UnormSrgb,
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            &[255, 255, 255, 255],
        )
        .create_view(&wgpu::TextureViewDescriptor::default());
        let supports = |f: wgpu::TextureFormat| {
            adapter
                .get_texture_format_features(f)
                .flags
                .sample_count_supported(MSAA_SAMPLES)
        };
        let msaa_supported = supports(COLOR_FORMAT)
            && supports(DEPTH_FORMAT)
            && adapter
                .get_texture_format_features(COLOR_FORMAT)
                .flags
                .contains(wgpu::TextureFormatFeatureFlags::MULTISAMPLE_RESOLVE);
        let gl = adapter.get_info().backend == wgpu::Backend::Gl;
        let software = adapter.get_info().device_type == wgpu::DeviceType::Cpu;
        Renderer {
            adapter,
            device,
            queue,
            shader,
            frame_layout,
            material_layout,
            pipeline_layout,
            pipelines: HashMap::new(),
            frame_buffer,
            frame_bind_group,
            sampler,
            white,
            msaa_supported,
            gl,
            targets: None,
            stroke_layer: None,
            init_time: start.elapsed(),
            last_timings: FrameTimings::default(),
            last_samples: 1,
            last_culled: false,
            last_redraw: Vec::new(),
            last_drawn: [0; 2],
            culled: Vec::new(),
            coverage: clusters::Coverage::default(),
            coverage_culling: software,
            culled_buffer: None,
        }
    }

    /// One line about the adapter in use: name, backend, type, driver, and MSAA support.
    pub fn adapter_summary(&self) -> String {
        format!(
            "{}; {}x MSAA {}",
            describe(&self.adapter.get_info()),
            MSAA_SAMPLES,
            if self.msaa_supported {
                "supported"
            } else {
                "not supported (MSAA requests render single-sampled)"
            }
        )
    }

    /// Whether the adapter is a software rasterizer (wgpu's [`wgpu::DeviceType::Cpu`]:
    /// lavapipe, llvmpipe, SwiftShader, WARP).
    pub fn is_software(&self) -> bool {
        self.adapter.get_info().device_type == wgpu::DeviceType::Cpu
    }

    /// Whether single-sampled frames that cull back faces also leave out the triangles that
    /// cover no pixel centre (they make no fragment, so no pixel changes; see
    /// `clusters::Coverage`). It costs a projection of every vertex per frame on the CPU and
    /// saves the GPU those triangles' set-up: the default is on for a software rasterizer
    /// ([`Renderer::is_software`]), where that set-up runs on one CPU thread, and off for a
    /// GPU. Turning it off is for comparing.
    pub fn set_coverage_culling(&mut self, on: bool) {
        self.coverage_culling = on;
    }

    /// How long instance, adapter and device creation (and the renderer's setup) took.
    pub fn init_time(&self) -> Duration {
        self.init_time
    }

    /// The stage timings of the last successful frame.
    pub fn last_timings(&self) -> FrameTimings {
        self.last_timings
    }

    /// Whether the device runs on the GL backend (where frames with an overlay are drawn
    /// single-sampled, see [`Renderer::last_sample_count`]).
    pub fn is_gl(&self) -> bool {
        self.gl
    }

    /// Samples per pixel a frame with anti-aliasing `aa` gets, with or without an overlay
    /// (strokes): 4 where `aa` asks for MSAA and the adapter and backend allow it, else 1.
    pub fn sample_count_for(&self, aa: AaMode, overlay: bool) -> u32 {
        if aa.msaa() && self.msaa_supported && !(self.gl && overlay) {
            MSAA_SAMPLES
        } else {
            1
        }
    }

    /// Samples per pixel the last frame used: 4 when it was multisampled, 1
    /// when not. A frame asks for MSAA through its [`AaMode`], but gets one sample where the
    /// adapter lacks 4x MSAA, and on the GL backend for frames with an overlay (see the
    /// README: a sampleable multisampled depth buffer breaks there).
    pub fn last_sample_count(&self) -> u32 {
        self.last_samples
    }

    /// Whether the last frame culled back faces. It does whenever the whole mesh lies beyond the
    /// near plane: for a mesh declared closed ([`GpuMesh::set_closed`]), and for one with hole
    /// patches ([`GpuMesh::set_hole_caps`]) unless the patches that face the eye cover more than
    /// a quarter of the image, or the redraw behind them would send more than the whole mesh
    /// again (then culling would not pay).
    pub fn last_culled(&self) -> bool {
        self.last_culled
    }

    /// The pixel rectangles `[x0, y0, x1, y1)` where the last frame drew back faces again,
    /// because a hole of an open mesh may show them there
    /// ([`HoleCaps::facing_rects`](inkshade_core::topology::HoleCaps::facing_rects)); empty
    /// when there were none.
    pub fn last_hole_redraw(&self) -> &[[u32; 4]] {
        &self.last_redraw
    }

    /// Triangles the last frame sent to the GPU, in its main draw and in the redraw of back faces
    /// behind holes ([`Renderer::last_hole_redraw`]). With back faces culled, clusters of
    /// triangles that all face away are not sent at all, so the first is less than
    /// [`GpuMesh::triangle_count`].
    pub fn last_drawn_triangles(&self) -> [usize; 2] {
        self.last_drawn
    }

    /// The wgpu device (for overlays and tools).
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    /// The wgpu queue.
    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    /// The largest image side this device can render.
    pub fn max_image_side(&self) -> u32 {
        self.device.limits().max_texture_dimension_2d
    }

    /// Uploads a mesh: vertex normals (face normals when the mesh has none), UVs, vertex colours,
    /// and per material its base colour and sRGB texture.
    ///
    /// # Errors
    /// [`GpuError::InvalidMesh`] for a mesh that breaks its invariants or exceeds the device's
    /// buffer size, [`GpuError::InvalidTexture`] for a bad texture, [`GpuError::Device`] when
    /// wgpu fails (e.g. out of memory).
    pub fn upload(&mut self, mesh: &Mesh) -> Result<GpuMesh, GpuError> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let scope_v = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let ctx = UploadContext {
            device: &self.device,
            queue: &self.queue,
            material_layout: &self.material_layout,
            sampler: &self.sampler,
            white: &self.white,
        };
        let result = gpu_mesh::upload(&ctx, mesh);
        let validation = pollster::block_on(scope_v.pop());
        let oom = pollster::block_on(scope.pop());
        if let Some(e) = oom.or(validation) {
            return Err(device_error("mesh upload", e));
        }
        result
    }

    fn pipeline(&mut self, key: PipelineKey) -> &wgpu::RenderPipeline {
        let Renderer {
            pipelines,
            device,
            shader,
            pipeline_layout,
            ..
        } = self;
        pipelines.entry(key).or_insert_with(|| {
            let (vs, fs) = match key.evaluate {
                Evaluate::Pixel if key.plain => ("vs_pixel_plain", "fs_pixel_plain"),
                Evaluate::Pixel => ("vs_pixel", "fs_pixel"),
                Evaluate::Vertex => ("vs_vertex", "fs_vertex"),
            };
            let attributes: &[wgpu::VertexAttribute] = if key.plain {
                &VERTEX_ATTRIBUTES[..2]
            } else {
                &VERTEX_ATTRIBUTES
            };
            let constants = key.spec.constants();
            let compilation_options = wgpu::PipelineCompilationOptions {
                constants: &constants,
                ..Default::default()
            };
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("inkshade mesh pipeline"),
                layout: Some(pipeline_layout),
                vertex: wgpu::VertexState {
                    module: shader,
                    entry_point: Some(vs),
                    compilation_options: compilation_options.clone(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<Vertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes,
                    })],
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    front_face: wgpu::FrontFace::Ccw,
                    // Open meshes show their back; the fragment shader flips the normal there.
                    cull_mode: match key.cull {
                        Cull::Off => None,
                        Cull::Back => Some(wgpu::Face::Back),
                        Cull::Front => Some(wgpu::Face::Front),
                    },
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: key.samples,
                    ..Default::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module: shader,
                    entry_point: Some(fs),
                    compilation_options,
                    targets: &[Some(wgpu::ColorTargetState {
                        format: COLOR_FORMAT,
                        blend: None,
                        write_mask: if key.surface {
                            wgpu::ColorWrites::ALL
                        } else {
                            wgpu::ColorWrites::empty()
                        },
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        })
    }

    fn check_size(&self, width: u32, height: u32) -> Result<(), GpuError> {
        let max = self.max_image_side();
        let reason = if width == 0 || height == 0 {
            "both sides must be at least 1 pixel".to_owned()
        } else if width > max || height > max {
            format!("this GPU renders at most {max} pixels per side; ask for a smaller image")
        } else {
            let padded = padded_row(width) as u64 * height as u64;
            let need = crate::memory::frame_bytes(width, height, self.is_software());
            // Asked once per size: the targets of the current size exist already.
            let same = self
                .targets
                .as_ref()
                .is_some_and(|t| t.width == width && t.height == height);
            let available = (!same).then(crate::memory::available_bytes).flatten();
            if padded > self.device.limits().max_buffer_size {
                format!(
                    "the readback needs {padded} bytes but this GPU allows buffers of at most {}",
                    self.device.limits().max_buffer_size
                )
            } else if let Some(available) = available.filter(|&a| need > a) {
                format!(
                    "its render targets, readback and image need about {}, but only {} of \
                     memory is available to this process; ask for at most about {} pixels \
                     (e.g. --size {side}x{side})",
                    crate::memory::human_bytes(need),
                    crate::memory::human_bytes(available),
                    crate::memory::pixels_that_fit(available, self.is_software()),
                    side = crate::memory::square_side_that_fits(available, self.is_software())
                        .min(max),
                )
            } else {
                return Ok(());
            }
        };
        Err(GpuError::InvalidSize {
            width,
            height,
            reason,
        })
    }

    fn ensure_targets(&mut self, width: u32, height: u32, samples: u32) {
        if let Some(t) = &self.targets
            && t.width == width
            && t.height == height
            && t.samples == samples
        {
            return;
        }
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let texture = |label, format, usage, sample_count| {
            self.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let color = texture(
            "inkshade colour",
            COLOR_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            1,
        );
        let view = |t: &wgpu::Texture| t.create_view(&wgpu::TextureViewDescriptor::default());
        let msaa_view = (samples > 1).then(|| {
            view(&texture(
                "inkshade colour msaa",
                COLOR_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
                samples,
            ))
        });
        // Sampled by overlays (the stroke layer's visibility test), except where a sampleable
        // multisampled depth breaks rendering (see `Renderer::gl`).
        let depth_usage = if samples > 1 && self.gl {
            wgpu::TextureUsages::RENDER_ATTACHMENT
        } else {
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING
        };
        let depth_view = view(&texture(
            "inkshade depth",
            DEPTH_FORMAT,
            depth_usage,
            samples,
        ));
        let padded = padded_row(width);
        let readback = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("inkshade readback"),
            size: padded as u64 * height as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        self.targets = Some(Targets {
            width,
            height,
            samples,
            color_view: view(&color),
            color,
            msaa_view,
            depth_view,
            readback,
            padded_row: padded,
        });
    }

    /// Renders `mesh` seen by `camera` with the illumination model of `params` and reads the
    /// image back. Same as [`Renderer::render_with`] without an overlay.
    ///
    /// # Errors
    /// As [`Renderer::render_with`].
    pub fn render(
        &mut self,
        mesh: &GpuMesh,
        camera: &Camera,
        params: &ShadingParams,
        opts: &FrameOptions,
    ) -> Result<Image, GpuError> {
        self.render_with(mesh, camera, params, opts, None)
    }

    /// Renders one frame: clears to the background, draws the mesh (resolving MSAA), lets
    /// `overlay` record its passes over the result with the scene depth, and reads the image
    /// back. Stage times go to [`Renderer::last_timings`] (the overlay's encoding counts as
    /// render).
    ///
    /// The camera's viewport should match `opts.width` × `opts.height` (the projection's aspect
    /// comes from the camera).
    ///
    /// # Errors
    /// [`GpuError::InvalidParams`] when `params.validate()` fails, [`GpuError::InvalidSize`] for
    /// a zero or too large size, [`GpuError::Device`] when wgpu reports an error, and whatever
    /// the overlay's `encode` returns.
    pub fn render_with(
        &mut self,
        mesh: &GpuMesh,
        camera: &Camera,
        params: &ShadingParams,
        opts: &FrameOptions,
        overlay: Option<&mut dyn Overlay>,
    ) -> Result<Image, GpuError> {
        params.validate().map_err(GpuError::InvalidParams)?;
        let (width, height) = (opts.width, opts.height);
        self.check_size(width, height)?;
        if opts.background.iter().any(|c| !c.is_finite()) {
            return Err(GpuError::InvalidParams(inkshade_core::ParamError::new(
                "background",
                format!("{:?}", opts.background),
                "it must be four finite numbers",
            )));
        }
        let t0 = Instant::now();
        // Every kind of wgpu error becomes a GpuError instead of the default panic (shader
        // translation failures, for one, are `Internal`). Scopes pop in reverse order.
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let internal = self.device.push_error_scope(wgpu::ErrorFilter::Internal);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let result = self.frame(mesh, camera, params, opts, overlay, t0);
        let validation = pollster::block_on(validation.pop());
        let internal = pollster::block_on(internal.pop());
        let oom = pollster::block_on(oom.pop());
        // The root cause first: an internal error (a shader that cannot be translated) makes
        // the later commands fail validation too.
        let errors = [internal, oom, validation];
        if let Some(e) = errors.into_iter().flatten().next() {
            return Err(device_error("rendering", e));
        }
        result
    }

    /// Renders one frame with stylized strokes: the mesh, then `strokes` (screen-space
    /// triangles from `inkshade_core::stroke`, in pixels of this frame) drawn through the
    /// stroke layer (max-blended coverage, centre-line depth test, composited over the image).
    /// `None` renders the mesh alone.
    ///
    /// With `opts.surface == false` the mesh only fills the depth buffer, so the image shows
    /// the lines on the background with hidden lines still removed.
    ///
    /// # Errors
    /// As [`Renderer::render_with`].
    pub fn render_lines(
        &mut self,
        mesh: &GpuMesh,
        camera: &Camera,
        params: &ShadingParams,
        opts: &FrameOptions,
        strokes: Option<&StrokeMesh>,
        depth: StrokeDepth,
    ) -> Result<Image, GpuError> {
        let Some(strokes) = strokes else {
            return self.render_with(mesh, camera, params, opts, None);
        };
        // The layer is moved out for the frame so the overlay can borrow it mutably while the
        // renderer is borrowed too; it goes back afterwards, also on error.
        let layer = match self.stroke_layer.take() {
            Some(l) => l,
            None => StrokeLayer::new(&self.device),
        };
        let mut overlay = StrokeOverlay {
            layer,
            strokes,
            depth,
        };
        let result = self.render_with(mesh, camera, params, opts, Some(&mut overlay));
        self.stroke_layer = Some(overlay.layer);
        result
    }

    /// Compiles what a frame with `params` and `kind` needs, ahead of the first real frame, by
    /// rendering a one-triangle stand-in (see [`WarmUp`]) at 16x16.
    ///
    /// Software drivers compile shaders to machine code at the first draw with a pipeline,
    /// which on lavapipe costs tens of milliseconds per pipeline; a caller that starts the
    /// renderer on a thread while it loads a model can pay that cost in parallel. A later
    /// frame with the same settings, at any size, then finds its pipelines ready.
    ///
    /// # Errors
    /// As [`Renderer::render_with`].
    pub fn warm_up(&mut self, params: &ShadingParams, kind: &WarmUp) -> Result<(), GpuError> {
        use inkshade_core::camera::CameraParams;
        use inkshade_core::mesh::{Material, Texture};
        use inkshade_core::stroke::StrokeVertex;

        let mut material = Material::default();
        if kind.textured {
            material.texture = Some(Texture {
                width: 1,
                height: 1,
                rgba8: vec![255; 4].into(),
                source: "warm-up".to_owned(),
            });
        }
        let stand_in = Mesh {
            positions: vec![Vec3::new(-1.0, -1.0, 0.0), Vec3::X, Vec3::Y],
            normals: Some(vec![Vec3::Z; 3]),
            uvs: kind.textured.then(|| vec![glam::Vec2::ZERO; 3]),
            indices: vec![[0, 1, 2]],
            material_ids: vec![0],
            materials: vec![material],
            ..Mesh::default()
        };
        let mut mesh = self.upload(&stand_in)?;
        mesh.set_closed(kind.closed);
        let Some(bounds) = mesh.bounds() else {
            return Ok(());
        };
        const SIDE: u32 = 16;
        let camera_params = CameraParams {
            ortho: kind.ortho,
            ..CameraParams::default()
        };
        let camera = Camera::frame(bounds, &camera_params, SIDE, SIDE);
        let opts = FrameOptions {
            width: SIDE,
            height: SIDE,
            surface: kind.surface,
            ..FrameOptions::default()
        };
        let stroke_mesh = kind.strokes.then(|| {
            let corner = |x: f32, y: f32| StrokeVertex {
                pos: glam::Vec2::new(x, y),
                half_width: 1.0,
                color: [0.0, 0.0, 0.0, 1.0],
                center: glam::Vec2::new(x, y),
                ..StrokeVertex::zeroed()
            };
            StrokeMesh {
                vertices: vec![corner(2.0, 2.0), corner(12.0, 2.0), corner(2.0, 12.0)],
                indices: vec![0, 1, 2],
            }
        });
        self.render_lines(
            &mesh,
            &camera,
            params,
            &opts,
            stroke_mesh.as_ref(),
            StrokeDepth::default(),
        )?;
        Ok(())
    }

    fn frame(
        &mut self,
        mesh: &GpuMesh,
        camera: &Camera,
        params: &ShadingParams,
        opts: &FrameOptions,
        overlay: Option<&mut dyn Overlay>,
        t0: Instant,
    ) -> Result<Image, GpuError> {
        let (width, height) = (opts.width, opts.height);
        let samples = self.sample_count_for(params.aa, overlay.is_some());
        debug_assert!(samples == 1 || params.aa != AaMode::None);
        self.ensure_targets(width, height, samples);
        let uniform = FrameUniform::new(camera, params);
        self.queue
            .write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&uniform));
        let (mut cull, mut redraw) = culling(mesh, camera, width, height);
        let all = || -> Vec<Vec<std::ops::Range<u32>>> {
            mesh.draws.iter().map(|d| vec![d.indices.clone()]).collect()
        };
        let t_cull = Instant::now();
        // How each cluster faces the eye, once per frame (only needed when culling).
        let facing: Vec<Facing> = match cull {
            Cull::Back => mesh.clusters.iter().map(|c| c.facing(camera)).collect(),
            _ => Vec::new(),
        };
        let facing_of = |i: usize| facing.get(i).copied().unwrap_or(Facing::Mixed);
        let side = EyeSide::new(camera);
        // Without MSAA, fragments come only from pixel centres: triangles that cover none are
        // left out as well (see `clusters::Coverage`).
        let mut coverage = std::mem::take(&mut self.coverage);
        let pixels = cull == Cull::Back && samples == 1 && self.coverage_culling;
        if pixels {
            coverage.project(camera.view_proj(), &mesh.cpu_positions, (width, height));
        }
        let coverage_ref = pixels.then_some(&coverage);
        // A culled frame sends a copy of the triangles the GPU may draw, in their order:
        // whole clusters that face the eye, and the triangles of mixed clusters that may (see
        // `EyeSide`). Per draw, its range in the copy. `front`: the main draw (back faces
        // culled); otherwise the back faces, for the redraw behind holes.
        let gather = |out: &mut Vec<u32>,
                      front: bool,
                      keep: &dyn Fn(usize, &clusters::Cluster) -> bool|
         -> Vec<Vec<std::ops::Range<u32>>> {
            mesh.draws
                .iter()
                .map(|d| {
                    let start = out.len();
                    for i in d.clusters.clone() {
                        let Some(c) = mesh.clusters.get(i) else {
                            continue;
                        };
                        if keep(i, c) {
                            side.append(
                                c,
                                facing_of(i),
                                front,
                                &mesh.cpu_indices,
                                &mesh.planes,
                                coverage_ref,
                                out,
                            );
                        }
                    }
                    let r = start as u32..out.len() as u32;
                    if r.is_empty() { Vec::new() } else { vec![r] }
                })
                .collect()
        };
        let mut culled = std::mem::take(&mut self.culled);
        culled.clear();
        let mut main_ranges = match cull {
            Cull::Back => gather(&mut culled, true, &|_, _| true),
            _ => all(),
        };
        // Per rectangle and draw, the back faces of the clusters that may lie inside it.
        let behind = |out: &mut Vec<u32>, rect: [u32; 4]| {
            gather(out, false, &|i, c| {
                facing_of(i) != Facing::Front && c.may_cover(camera, rect)
            })
        };
        let count = |r: &[Vec<std::ops::Range<u32>>]| -> usize {
            r.iter().flatten().map(|r| r.len() / 3).sum()
        };
        let main_end = culled.len();
        let mut redraw_ranges: Vec<Vec<Vec<std::ops::Range<u32>>>> =
            redraw.iter().map(|&r| behind(&mut culled, r)).collect();
        // A cluster behind several rectangles is sent once per rectangle: one rectangle around
        // them all may send less.
        if redraw.len() > 1 {
            let union = redraw.iter().fold([u32::MAX, u32::MAX, 0, 0], |a, r| {
                [
                    a[0].min(r[0]),
                    a[1].min(r[1]),
                    a[2].max(r[2]),
                    a[3].max(r[3]),
                ]
            });
            let mut one_buf = Vec::new();
            let one = behind(&mut one_buf, union);
            if count(&one) < redraw_ranges.iter().map(|r| count(r)).sum::<usize>() {
                culled.truncate(main_end);
                let shift = main_end as u32;
                culled.extend_from_slice(&one_buf);
                redraw = vec![union];
                redraw_ranges = vec![
                    one.into_iter()
                        .map(|rs| {
                            rs.into_iter()
                                .map(|r| r.start + shift..r.end + shift)
                                .collect()
                        })
                        .collect(),
                ];
            }
        }
        let mut sent = [
            count(&main_ranges),
            redraw_ranges.iter().map(|r| count(r)).sum(),
        ];
        // The redraw's triangles mostly fall outside its scissor, where they cost only their
        // vertices and set-up, while culling saves rasterizing every back face: it pays unless
        // the redraw sends more than the whole mesh again. Otherwise draw it all once.
        if !redraw.is_empty() && sent[0] + sent[1] > 2 * mesh.triangle_count() {
            cull = Cull::Off;
            redraw.clear();
            redraw_ranges.clear();
            main_ranges = all();
            sent = [count(&main_ranges), 0];
        }
        // The copy goes to the GPU; an uncull frame draws from the mesh's own index buffer.
        let index_buffer = if cull == Cull::Back {
            let bytes = std::mem::size_of_val(culled.as_slice()) as u64;
            let fits = self
                .culled_buffer
                .as_ref()
                .is_some_and(|(_, size)| *size >= bytes.max(4));
            if !fits {
                let size = bytes.max(4).next_power_of_two();
                let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("inkshade culled indices"),
                    size,
                    usage: wgpu::BufferUsages::INDEX | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                self.culled_buffer = Some((buffer, size));
            }
            match &self.culled_buffer {
                Some((buffer, _)) => {
                    if !culled.is_empty() {
                        self.queue
                            .write_buffer(buffer, 0, bytemuck::cast_slice(&culled));
                    }
                    buffer.clone()
                }
                None => mesh.indices.clone(),
            }
        } else {
            mesh.indices.clone()
        };
        self.culled = culled;
        self.coverage = coverage;
        self.last_drawn = sent;
        let cull_time = t_cull.elapsed();
        let key = |textured: bool, cull: Cull| PipelineKey {
            samples,
            evaluate: params.evaluate,
            surface: opts.surface,
            cull,
            plain: !textured && !mesh.has_vertex_colors() && params.evaluate == Evaluate::Pixel,
            spec: ShaderSpec::new(&uniform, textured),
        };
        for textured in [false, true] {
            if mesh.draws.iter().any(|d| d.textured == textured) {
                self.pipeline(key(textured, cull));
                if !redraw.is_empty() {
                    self.pipeline(key(textured, Cull::Front));
                }
            }
        }
        let Some(targets) = self.targets.as_ref() else {
            return Err(GpuError::Device {
                stage: "render target allocation",
                message: "no render target".to_owned(),
            });
        };
        let pipelines = [false, true].map(|t| self.pipelines.get(&key(t, cull)));
        let redraw_pipelines = [false, true].map(|t| self.pipelines.get(&key(t, Cull::Front)));
        let upload = t0.elapsed();

        // The mesh pass, then the overlay's passes (strokes), in one encoder.
        let t1 = Instant::now();
        let [r, g, b, a] = opts.background.map(|c| c as f64);
        let clear = wgpu::Color {
            r: r * a,
            g: g * a,
            b: b * a,
            a,
        };
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("inkshade frame"),
            });
        {
            let (view, resolve_target) = match &targets.msaa_view {
                Some(msaa) => (msaa, Some(&targets.color_view)),
                None => (&targets.color_view, None),
            };
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("inkshade main pass"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(clear),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &targets.depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &self.frame_bind_group, &[]);
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_index_buffer(index_buffer.slice(..), wgpu::IndexFormat::Uint32);
            draw_ranges(&mut pass, mesh, pipelines, &main_ranges);
            // Where a hole may show the inside, the back faces that culling dropped.
            for (&[x0, y0, x1, y1], per_draw) in redraw.iter().zip(&redraw_ranges) {
                pass.set_scissor_rect(x0, y0, x1 - x0, y1 - y0);
                draw_ranges(&mut pass, mesh, redraw_pipelines, per_draw);
            }
        }
        if let Some(o) = overlay {
            let ctx = OverlayContext {
                device: &self.device,
                queue: &self.queue,
                color_format: COLOR_FORMAT,
                depth_format: DEPTH_FORMAT,
                sample_count: samples,
                width,
                height,
                camera,
                color_view: &targets.color_view,
                depth_view: &targets.depth_view,
                frame_layout: &self.frame_layout,
                frame_bind_group: &self.frame_bind_group,
            };
            o.encode(&ctx, &mut encoder)?;
        }
        // The copy out goes in the same submission, and the buffer is mapped behind it: one
        // wait for the whole frame.
        encode_copy_out(&mut encoder, targets);
        self.queue.submit([encoder.finish()]);
        let (tx, rx) = mpsc::channel();
        targets
            .readback
            .map_async(wgpu::MapMode::Read, .., move |r| {
                // The receiver lives until after the poll below; a failed send only means it
                // is gone, and then nobody needs the result.
                let _ = tx.send(r);
            });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| GpuError::Device {
                stage: "rendering",
                message: e.to_string(),
            })?;
        let render = t1.elapsed();

        let t2 = Instant::now();
        // Over an opaque background every pixel is opaque (the surface writes alpha 1, and
        // "over" and MSAA resolves of opaque pixels stay opaque), so nothing is premultiplied.
        let opaque = opts.background[3] >= 1.0;
        let image = read_mapped(targets, rx, !opaque)?;
        self.last_timings = FrameTimings {
            upload,
            cull: cull_time,
            render,
            readback: t2.elapsed(),
        };
        self.last_samples = samples;
        self.last_culled = cull == Cull::Back;
        self.last_redraw = redraw;
        Ok(image)
    }
}

/// Copies the frame's colour target into the readback buffer (rows padded to wgpu's alignment).
fn encode_copy_out(encoder: &mut wgpu::CommandEncoder, targets: &Targets) {
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: &targets.color,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &targets.readback,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(targets.padded_row),
                rows_per_image: Some(targets.height),
            },
        },
        wgpu::Extent3d {
            width: targets.width,
            height: targets.height,
            depth_or_array_layers: 1,
        },
    );
}

/// The image in the readback buffer once its map (reported on `mapped`) has completed: rows
/// un-padded, colour un-premultiplied (when `premultiplied`: a translucent background). The
/// buffer is unmapped again.
fn read_mapped(
    targets: &Targets,
    mapped: mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>,
    premultiplied: bool,
) -> Result<Image, GpuError> {
    let (width, height) = (targets.width, targets.height);
    let map_err = |message: String| GpuError::Device {
        stage: "readback",
        message,
    };
    match mapped.try_recv() {
        Ok(Ok(())) => {}
        Ok(Err(e)) => return Err(map_err(e.to_string())),
        Err(e) => return Err(map_err(format!("the map did not complete: {e}"))),
    }
    let row = width as usize * 4;
    let bytes = row * height as usize;
    let mut rgba8 = Vec::new();
    rgba8
        .try_reserve_exact(bytes)
        .map_err(|_| GpuError::InvalidSize {
            width,
            height,
            reason: format!(
                "the image needs {} of memory for its pixels, which cannot be allocated; ask for a \
             smaller --size",
                crate::memory::human_bytes(bytes as u64)
            ),
        })?;
    {
        let data = targets
            .readback
            .get_mapped_range(..)
            .map_err(|e| map_err(e.to_string()))?;
        for chunk in data
            .chunks(targets.padded_row as usize)
            .take(height as usize)
        {
            rgba8.extend_from_slice(chunk.get(..row).unwrap_or(chunk));
        }
    }
    targets.readback.unmap();
    if premultiplied {
        unpremultiply(&mut rgba8);
    }
    Ok(Image {
        width,
        height,
        rgba8,
    })
}

/// Draws the index `ranges` of each of `mesh`'s draws with the pipeline for its kind
/// (`pipelines[textured]`), binding each pipeline and material once.
fn draw_ranges(
    pass: &mut wgpu::RenderPass<'_>,
    mesh: &GpuMesh,
    pipelines: [Option<&wgpu::RenderPipeline>; 2],
    ranges: &[Vec<std::ops::Range<u32>>],
) {
    let mut bound = None;
    for (draw, ranges) in mesh.draws.iter().zip(ranges) {
        let Some(pipeline) = pipelines[usize::from(draw.textured)] else {
            continue;
        };
        if ranges.is_empty() {
            continue;
        }
        if bound != Some(draw.textured) {
            pass.set_pipeline(pipeline);
            bound = Some(draw.textured);
        }
        pass.set_bind_group(1, &draw.bind_group, &[]);
        for r in ranges {
            pass.draw_indexed(r.clone(), 0, 0..1);
        }
    }
}

/// Which faces a frame of `mesh` culls, and the rectangles where it draws back faces again.
fn culling(mesh: &GpuMesh, camera: &Camera, width: u32, height: u32) -> (Cull, Vec<[u32; 4]>) {
    /// More rectangles than this are merged into their bounding rectangle.
    const MAX_RECTS: usize = 8;
    if !wholly_beyond_near(mesh, camera) {
        return (Cull::Off, Vec::new());
    }
    if mesh.is_closed() {
        return (Cull::Back, Vec::new());
    }
    let Some(caps) = mesh.hole_caps() else {
        return (Cull::Off, Vec::new());
    };
    let mut rects: Vec<[u32; 4]> = caps
        .facing_rects(camera)
        .into_iter()
        .map(|[x0, y0, x1, y1]| [x0, y0, x1.min(width), y1.min(height)])
        .filter(|r| r[0] < r[2] && r[1] < r[3])
        .collect();
    if rects.len() > MAX_RECTS {
        let all = rects.iter().fold([u32::MAX, u32::MAX, 0, 0], |a, r| {
            [
                a[0].min(r[0]),
                a[1].min(r[1]),
                a[2].max(r[2]),
                a[3].max(r[3]),
            ]
        });
        rects = vec![all];
    }
    let area: u64 = rects
        .iter()
        .map(|r| u64::from(r[2] - r[0]) * u64::from(r[3] - r[1]))
        .sum();
    // Redrawing most of the image would cost more than culling saves.
    if 4 * area > u64::from(width) * u64::from(height) {
        (Cull::Off, Vec::new())
    } else {
        (Cull::Back, rects)
    }
}

/// Whether all of `mesh` lies beyond `camera`'s near plane (and so in front of the eye): then
/// back-face culling of a closed mesh is exact. Either bound may prove it: the tight sphere
/// around the vertices (what the CLI frames, so the near plane sits just inside the box's own
/// sphere) or the eight corners of the bounding box.
fn wholly_beyond_near(mesh: &GpuMesh, camera: &Camera) -> bool {
    let Some(b) = mesh.bounds() else {
        return false;
    };
    // View space looks down -Z: depth is -z.
    let depth = |p: Vec3| -camera.view.transform_point3(p).z;
    let beyond = |d: f32| d.is_finite() && d > camera.near;
    let (center, radius) = mesh
        .bounding_sphere()
        .unwrap_or((b.center(), 0.5 * b.diagonal()));
    if beyond(depth(center) - radius) {
        return true;
    }
    (0..8).all(|i| {
        let pick = |bit: u32, lo: f32, hi: f32| if i & bit == 0 { lo } else { hi };
        beyond(depth(Vec3::new(
            pick(1, b.min.x, b.max.x),
            pick(2, b.min.y, b.max.y),
            pick(4, b.min.z, b.max.z),
        )))
    })
}

/// Bytes per row of the readback buffer: `width * 4` rounded up to wgpu's copy alignment.
fn padded_row(width: u32) -> u32 {
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    (width * 4).div_ceil(align) * align
}

/// The target holds premultiplied colour (the clear colour is premultiplied and MSAA resolves
/// average coverage); images are straight alpha. Only partly transparent pixels change.
fn unpremultiply(rgba8: &mut [u8]) {
    for px in rgba8.chunks_exact_mut(4) {
        let a = px[3];
        if a == 0 || a == 255 {
            continue;
        }
        let af = a as f32 / 255.0;
        for c in &mut px[..3] {
            let lin = srgb_to_linear(*c as f32 / 255.0) / af;
            *c = (linear_to_srgb(lin) * 255.0).round() as u8;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_padded_to_256_bytes() {
        assert_eq!(padded_row(1), 256);
        assert_eq!(padded_row(64), 256);
        assert_eq!(padded_row(65), 512);
        assert_eq!(padded_row(1024), 4096);
    }

    #[test]
    fn unpremultiply_restores_straight_colour() {
        // Linear 0.5 red at alpha 0.5, premultiplied: linear 0.25 -> sRGB 137.
        let mut px = vec![137, 0, 0, 128, 10, 20, 30, 255, 0, 0, 0, 0];
        unpremultiply(&mut px);
        let want =
            (linear_to_srgb(srgb_to_linear(137.0 / 255.0) / (128.0 / 255.0)) * 255.0).round() as u8;
        assert_eq!(px[0], want);
        assert!((px[0] as i32 - 188).abs() <= 2, "{}", px[0]);
        assert_eq!(&px[4..], &[10, 20, 30, 255, 0, 0, 0, 0]);
    }

    #[test]
    fn frame_uniform_matches_the_wgsl_layout() {
        // mesh.wgsl: 2 mat4 + 8 vec4<f32> + 2 vec4<u32> + 8 bands.
        assert_eq!(
            std::mem::size_of::<FrameUniform>(),
            2 * 64 + 8 * 16 + 2 * 16 + 8 * 16
        );
    }
}
