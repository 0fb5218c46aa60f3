//! The renderer: one wgpu device with its pipelines and targets, and the frame: plan the draws,
//! record the mesh pass and the overlays, then read the image back or leave it in the caller's
//! view.

use std::time::{Duration, Instant};

use bytemuck::Zeroable;
use glam::Vec3;
use inkshade_core::camera::Camera;
use inkshade_core::illum::{AaMode, Evaluate, ShadingParams};
use inkshade_core::mesh::Mesh;
use inkshade_core::stroke::StrokeMesh;

use crate::cull::{self, Cull, DrawPlan, Ranges};
use crate::device::{self, GpuOptions, describe, device_error, is_software};
use crate::error::GpuError;
use crate::gpu_mesh::{self, GpuMesh, UploadContext};
use crate::overlay::{Overlay, OverlayContext, StrokeOverlay};
use crate::pipelines::{FrameUniform, PipelineKey, Pipelines, ShaderSpec};
use crate::strokes::{StrokeDepth, StrokeLayer};
use crate::targets::{
    COLOR_FORMAT, DEPTH_FORMAT, Image, MSAA_SAMPLES, Readback, Targets, msaa_supported, padded_row,
};
use crate::tuning::RasterTuning;

/// What one frame should look like.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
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

/// Wall-clock time of the stages of a frame.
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

/// What a frame did: its stage times, samples, culling and the triangles it sent.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FrameReport {
    /// Wall-clock time of the frame's stages.
    pub timings: FrameTimings,
    /// Samples per pixel: 4 when the frame was multisampled, 1 when not. A frame asks for MSAA
    /// through its [`AaMode`], but gets one sample where the adapter (or the view's format)
    /// lacks 4x MSAA, and on the GL backend for frames with an overlay (a sampleable
    /// multisampled depth buffer breaks there).
    pub samples: u32,
    /// Whether the frame culled back faces. It does whenever the whole mesh lies beyond the
    /// near plane: for a mesh declared closed ([`GpuMesh::set_closed`]), and, with
    /// [`RasterTuning::hole_redraw`], for one with hole patches ([`GpuMesh::set_hole_caps`])
    /// unless the patches that face the eye cover more than a quarter of the image, or the
    /// redraw behind them would send more than the whole mesh again (then culling would not
    /// pay).
    pub culled: bool,
    /// The pixel rectangles `[x0, y0, x1, y1)` where the frame drew back faces again, because
    /// a hole of an open mesh may show them there
    /// ([`HoleCaps::facing_rects`](inkshade_core::topology::HoleCaps::facing_rects)); empty
    /// when there were none.
    pub hole_redraw: Vec<[u32; 4]>,
    /// Triangles the frame sent to the GPU, in its main draw and in the redraw of back faces
    /// behind holes. With [`RasterTuning::cpu_cull`] and back faces culled, clusters of
    /// triangles that all face away are not sent at all, so the first is less than
    /// [`GpuMesh::triangle_count`].
    pub drawn_triangles: [usize; 2],
}

/// A frame that was read back: the image and what the frame did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Frame {
    /// The rendered image.
    pub image: Image,
    /// What the frame did.
    pub report: FrameReport,
}

/// A caller's texture view to draw a frame into ([`Renderer::render_to_view`]).
#[derive(Clone, Copy, Debug)]
pub struct ViewTarget<'a> {
    /// The view: single-sampled, `RENDER_ATTACHMENT` usage, of the frame's size. An sRGB
    /// format gets the shaders' linear output encoded on write, as the read-back image is.
    pub view: &'a wgpu::TextureView,
    /// The view's format.
    pub format: wgpu::TextureFormat,
}

/// Where a frame's colour goes.
#[derive(Clone, Copy)]
enum Output<'a> {
    /// The renderer's own image, read back.
    Readback,
    /// The caller's view.
    View(ViewTarget<'a>),
}

impl Output<'_> {
    /// The format of the colour image.
    fn format(&self) -> wgpu::TextureFormat {
        match self {
            Output::Readback => COLOR_FORMAT,
            Output::View(t) => t.format,
        }
    }
}

/// The offscreen renderer: one wgpu device, its pipelines, and reusable targets.
pub struct Renderer {
    /// The adapter, when the renderer opened the device itself.
    adapter: Option<wgpu::Adapter>,
    info: wgpu::AdapterInfo,
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipelines: Pipelines,
    sampler: wgpu::Sampler,
    white: wgpu::TextureView,
    /// 4x MSAA for [`COLOR_FORMAT`].
    msaa_supported: bool,
    /// The GL backend: there (wgpu 30 on llvmpipe, Mesa 22.3) a multisampled depth target
    /// that is also bindable as a texture leaves the resolved image black, so MSAA depth is not
    /// made sampleable and frames with an overlay render single-sampled.
    gl: bool,
    tuning: RasterTuning,
    targets: Option<Targets>,
    readback: Option<Readback>,
    /// The stroke layers' pipelines and buffers, one per line set, made on the first frame
    /// with that many sets.
    stroke_layers: Vec<StrokeLayer>,
    init_time: Duration,
    /// The buffers of the draw plans (see [`DrawPlan`]), kept for their capacity.
    scratch: cull::Scratch,
    /// The GPU buffer that a culled frame's index copy goes to, and its size in bytes.
    culled_buffer: Option<(wgpu::Buffer, u64)>,
}

impl Renderer {
    /// Creates the instance, picks an adapter (real GPU, then lavapipe, then llvmpipe) and opens
    /// a device on it.
    ///
    /// # Errors
    /// [`GpuError::NoAdapter`] when no adapter exists or none opens a device;
    /// [`GpuError::InvalidTuning`] for a bad `INKSHADE_RASTER_TUNING`.
    pub fn new(options: &GpuOptions) -> Result<Self, GpuError> {
        let start = Instant::now();
        let (adapter, device, queue) = device::open(options)?;
        Self::build(Some(adapter), device, queue, start)
    }

    /// A renderer on the caller's device and queue (a host engine's), which it draws with
    /// from then on. The raster tuning comes from the device's adapter
    /// ([`wgpu::Device::adapter_info`], see [`RasterTuning::for_adapter`]; a host may replace
    /// it with [`Renderer::set_raster_tuning`]); `options.backend` is ignored. MSAA is used
    /// where wgpu guarantees it for the device's features.
    ///
    /// # Errors
    /// [`GpuError::InvalidTuning`] for a bad `INKSHADE_RASTER_TUNING`.
    pub fn from_device(
        device: wgpu::Device,
        queue: wgpu::Queue,
        options: &GpuOptions,
    ) -> Result<Self, GpuError> {
        // The device exists already: nothing in the options applies to it yet.
        let GpuOptions { backend: _ } = options;
        Self::build(None, device, queue, Instant::now())
    }

    fn build(
        adapter: Option<wgpu::Adapter>,
        device: wgpu::Device,
        queue: wgpu::Queue,
        start: Instant,
    ) -> Result<Self, GpuError> {
        let info = adapter
            .as_ref()
            .map_or_else(|| device.adapter_info(), wgpu::Adapter::get_info);
        let tuning = RasterTuning::for_adapter(&info)?;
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
        let msaa_supported = msaa_supported(adapter.as_ref(), device.features(), COLOR_FORMAT);
        let gl = info.backend == wgpu::Backend::Gl;
        Ok(Renderer {
            adapter,
            info,
            pipelines: Pipelines::new(&device),
            device,
            queue,
            sampler,
            white,
            msaa_supported,
            gl,
            tuning,
            targets: None,
            readback: None,
            stroke_layers: Vec::new(),
            init_time: start.elapsed(),
            scratch: cull::Scratch::default(),
            culled_buffer: None,
        })
    }

    /// One line about the adapter in use: name, backend, type, driver, MSAA support, and the
    /// raster tuning.
    pub fn adapter_summary(&self) -> String {
        format!(
            "{}; {}x MSAA {}; raster tuning {}",
            describe(&self.info),
            MSAA_SAMPLES,
            if self.msaa_supported {
                "supported"
            } else {
                "not supported (MSAA requests render single-sampled)"
            },
            self.tuning.name()
        )
    }

    /// The adapter's description (see [`is_software`](crate::is_software)).
    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.info
    }

    /// The raster tuning in use ([`RasterTuning::for_adapter`] unless set).
    pub fn raster_tuning(&self) -> RasterTuning {
        self.tuning
    }

    /// Replaces the raster tuning: for comparing the two paths, or a host's own policy. The
    /// images stay the same; what the CPU and the GPU do for them changes.
    pub fn set_raster_tuning(&mut self, tuning: RasterTuning) {
        self.tuning = tuning;
    }

    /// How long instance, adapter and device creation (and the renderer's setup) took.
    pub fn init_time(&self) -> Duration {
        self.init_time
    }

    /// Whether the device runs on the GL backend (where frames with an overlay are drawn
    /// single-sampled, see [`FrameReport::samples`]).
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
            material_layout: &self.pipelines.material_layout,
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

    fn check_size(&self, width: u32, height: u32) -> Result<(), GpuError> {
        let max = self.max_image_side();
        let reason = if width == 0 || height == 0 {
            "both sides must be at least 1 pixel".to_owned()
        } else if width > max || height > max {
            format!("this GPU renders at most {max} pixels per side; ask for a smaller image")
        } else {
            let software = is_software(&self.info);
            let padded = padded_row(width) as u64 * height as u64;
            let need = crate::memory::frame_bytes(width, height, software);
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
                    crate::memory::pixels_that_fit(available, software),
                    side = crate::memory::square_side_that_fits(available, software).min(max),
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

    fn ensure_targets(&mut self, (width, height, samples): (u32, u32, u32), output: Output<'_>) {
        let format = output.format();
        if self
            .targets
            .as_ref()
            .is_none_or(|t| !t.fits(width, height, samples, format))
        {
            let size = (width, height, samples);
            self.targets = Some(Targets::new(&self.device, size, format, self.gl));
        }
        if matches!(output, Output::Readback)
            && self
                .readback
                .as_ref()
                .is_none_or(|r| (r.width, r.height) != (width, height))
        {
            self.readback = Some(Readback::new(&self.device, width, height));
        }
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
    ) -> Result<Frame, GpuError> {
        self.render_with(mesh, camera, params, opts, None)
    }

    /// Renders one frame: clears to the background, draws the mesh (resolving MSAA), lets
    /// `overlay` record its passes over the result with the scene depth, and reads the image
    /// back. The report's render time includes the overlay's encoding.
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
    ) -> Result<Frame, GpuError> {
        let (image, report) =
            self.guarded(mesh, camera, params, opts, overlay, Output::Readback)?;
        let image = image.ok_or_else(|| GpuError::Device {
            stage: "readback",
            message: "no image was read back".to_owned(),
        })?;
        Ok(Frame { image, report })
    }

    /// Renders one frame into the caller's `target` (a view of the frame's size,
    /// `opts.width` × `opts.height`) instead of reading it back: the host presents or samples
    /// it. The frame's commands are submitted on the renderer's queue but not waited for, so
    /// the report's render time covers encoding and submission, and its readback is zero.
    /// Pipelines are made per format, once.
    ///
    /// `overlay`, when given, draws over `target.view` in `target.format` (see
    /// [`OverlayContext::color_format`]).
    ///
    /// # Errors
    /// As [`Renderer::render_with`]; a view that does not match the frame is a
    /// [`GpuError::Device`] (wgpu's validation).
    pub fn render_to_view(
        &mut self,
        target: ViewTarget<'_>,
        mesh: &GpuMesh,
        camera: &Camera,
        params: &ShadingParams,
        opts: &FrameOptions,
        overlay: Option<&mut dyn Overlay>,
    ) -> Result<FrameReport, GpuError> {
        let output = Output::View(target);
        Ok(self.guarded(mesh, camera, params, opts, overlay, output)?.1)
    }

    /// Checks the parameters and size, and runs the frame inside wgpu error scopes.
    fn guarded(
        &mut self,
        mesh: &GpuMesh,
        camera: &Camera,
        params: &ShadingParams,
        opts: &FrameOptions,
        overlay: Option<&mut dyn Overlay>,
        output: Output<'_>,
    ) -> Result<(Option<Image>, FrameReport), GpuError> {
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
        let result = self.frame(mesh, camera, params, opts, overlay, output, t0);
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
    ) -> Result<Frame, GpuError> {
        let sets: Vec<(&StrokeMesh, StrokeDepth)> =
            strokes.map(|s| (s, depth)).into_iter().collect();
        self.render_line_sets(mesh, camera, params, opts, &sets)
    }

    /// [`Renderer::render_lines`] with several stroke layers, one per line set, drawn and
    /// composited in the order given: each set's strokes are max-blended in a layer of their
    /// own (so overlaps within a set count once) and composited over the image and the sets
    /// before it, so a later set covers an earlier one where both draw. Each set has its own
    /// depth test ([`StrokeDepth::hidden`] draws only the lines behind the surface). An empty
    /// slice renders the mesh alone.
    ///
    /// # Errors
    /// As [`Renderer::render_with`].
    pub fn render_line_sets(
        &mut self,
        mesh: &GpuMesh,
        camera: &Camera,
        params: &ShadingParams,
        opts: &FrameOptions,
        sets: &[(&StrokeMesh, StrokeDepth)],
    ) -> Result<Frame, GpuError> {
        self.with_strokes(sets, |r, overlay| {
            r.render_with(mesh, camera, params, opts, overlay)
        })
    }

    /// [`Renderer::render_lines`] into the caller's `target`, as [`Renderer::render_to_view`]
    /// draws: no readback, commands submitted but not waited for.
    ///
    /// # Errors
    /// As [`Renderer::render_to_view`].
    #[allow(
        clippy::too_many_arguments,
        reason = "render_lines' inputs plus the target"
    )]
    pub fn render_lines_to_view(
        &mut self,
        target: ViewTarget<'_>,
        mesh: &GpuMesh,
        camera: &Camera,
        params: &ShadingParams,
        opts: &FrameOptions,
        strokes: Option<&StrokeMesh>,
        depth: StrokeDepth,
    ) -> Result<FrameReport, GpuError> {
        let sets: Vec<(&StrokeMesh, StrokeDepth)> =
            strokes.map(|s| (s, depth)).into_iter().collect();
        self.render_line_sets_to_view(target, mesh, camera, params, opts, &sets)
    }

    /// [`Renderer::render_line_sets`] into the caller's `target`, as
    /// [`Renderer::render_to_view`] draws.
    ///
    /// # Errors
    /// As [`Renderer::render_to_view`].
    pub fn render_line_sets_to_view(
        &mut self,
        target: ViewTarget<'_>,
        mesh: &GpuMesh,
        camera: &Camera,
        params: &ShadingParams,
        opts: &FrameOptions,
        sets: &[(&StrokeMesh, StrokeDepth)],
    ) -> Result<FrameReport, GpuError> {
        self.with_strokes(sets, |r, overlay| {
            r.render_to_view(target, mesh, camera, params, opts, overlay)
        })
    }

    /// Runs `draw` with the stroke overlay of `sets` (none without sets). The layers are
    /// moved out for the frame so the overlay can borrow them mutably while the renderer is
    /// borrowed too; they go back afterwards, also on error.
    fn with_strokes<T>(
        &mut self,
        sets: &[(&StrokeMesh, StrokeDepth)],
        draw: impl FnOnce(&mut Self, Option<&mut dyn Overlay>) -> Result<T, GpuError>,
    ) -> Result<T, GpuError> {
        if sets.is_empty() {
            return draw(self, None);
        }
        let mut layers = std::mem::take(&mut self.stroke_layers);
        while layers.len() < sets.len() {
            layers.push(StrokeLayer::new(&self.device));
        }
        let mut overlay = StrokeOverlay { layers, sets };
        let result = draw(self, Some(&mut overlay));
        self.stroke_layers = overlay.layers;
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
        let camera_params = {
            let mut o = CameraParams::default();
            o.ortho = kind.ortho;
            o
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

    /// The samples per pixel of a frame into `output`.
    fn samples_for(&self, aa: AaMode, overlay: bool, output: Output<'_>) -> u32 {
        let samples = self.sample_count_for(aa, overlay);
        match output {
            Output::View(t)
                if samples > 1
                    && !msaa_supported(self.adapter.as_ref(), self.device.features(), t.format) =>
            {
                1
            }
            _ => samples,
        }
    }

    /// The index buffer a frame with `plan` draws from: the plan's copy of the indices, or the
    /// mesh's own.
    fn index_buffer(&mut self, mesh: &GpuMesh, plan: &DrawPlan) -> wgpu::Buffer {
        let Some(indices) = plan.indices() else {
            return mesh.indices.clone();
        };
        let bytes = std::mem::size_of_val(indices) as u64;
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
                if !indices.is_empty() {
                    self.queue
                        .write_buffer(buffer, 0, bytemuck::cast_slice(indices));
                }
                buffer.clone()
            }
            None => mesh.indices.clone(),
        }
    }

    /// The targets of a frame into `output`, its readback (for [`Output::Readback`]), and the
    /// single-sample colour view the frame resolves into.
    fn attachments<'a>(
        &'a self,
        output: Output<'a>,
    ) -> Result<(&'a Targets, Option<&'a Readback>, &'a wgpu::TextureView), GpuError> {
        let missing = |what: &str| GpuError::Device {
            stage: "render target allocation",
            message: format!("no {what}"),
        };
        let targets = self
            .targets
            .as_ref()
            .ok_or_else(|| missing("render target"))?;
        match output {
            Output::View(t) => Ok((targets, None, t.view)),
            Output::Readback => {
                let readback = self.readback.as_ref().ok_or_else(|| missing("readback"))?;
                Ok((targets, Some(readback), &readback.color_view))
            }
        }
    }

    /// Submits the frame's `encoder`; with a `readback`, copies the image out in the same
    /// submission, waits for it (one wait for the whole frame) and reads it. The image, and
    /// the render and readback times (render counted from `t1`).
    fn finish(
        &self,
        mut encoder: wgpu::CommandEncoder,
        readback: Option<&Readback>,
        premultiplied: bool,
        t1: Instant,
    ) -> Result<(Option<Image>, Duration, Duration), GpuError> {
        let Some(readback) = readback else {
            self.queue.submit([encoder.finish()]);
            return Ok((None, t1.elapsed(), Duration::ZERO));
        };
        readback.encode_copy_out(&mut encoder);
        self.queue.submit([encoder.finish()]);
        let mapped = readback.map();
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| GpuError::Device {
                stage: "rendering",
                message: e.to_string(),
            })?;
        let render = t1.elapsed();
        let t2 = Instant::now();
        let image = readback.read(mapped, premultiplied)?;
        Ok((Some(image), render, t2.elapsed()))
    }

    #[allow(
        clippy::too_many_arguments,
        reason = "the frame's inputs, passed on from the public render calls"
    )]
    fn frame(
        &mut self,
        mesh: &GpuMesh,
        camera: &Camera,
        params: &ShadingParams,
        opts: &FrameOptions,
        overlay: Option<&mut dyn Overlay>,
        output: Output<'_>,
        t0: Instant,
    ) -> Result<(Option<Image>, FrameReport), GpuError> {
        let (width, height) = (opts.width, opts.height);
        let samples = self.samples_for(params.aa, overlay.is_some(), output);
        debug_assert!(samples == 1 || params.aa != AaMode::None);
        self.ensure_targets((width, height, samples), output);
        let uniform = FrameUniform::new(camera, params);
        self.pipelines.write_frame(&self.queue, &uniform);
        let scratch = std::mem::take(&mut self.scratch);
        let mut plan = DrawPlan::new(
            mesh,
            camera,
            (width, height),
            samples,
            &self.tuning,
            scratch,
        );
        let index_buffer = self.index_buffer(mesh, &plan);
        self.scratch = plan.take_scratch();
        let format = output.format();
        let key = |textured: bool, cull: Cull| PipelineKey {
            format,
            samples,
            evaluate: params.evaluate,
            surface: opts.surface,
            cull,
            plain: !textured && !mesh.has_vertex_colors() && params.evaluate == Evaluate::Pixel,
            spec: ShaderSpec::new(&uniform, textured),
        };
        for textured in [false, true] {
            if mesh.draws.iter().any(|d| d.textured == textured) {
                self.pipelines
                    .prepare(&self.device, key(textured, plan.cull));
                if !plan.redraw.is_empty() {
                    self.pipelines
                        .prepare(&self.device, key(textured, Cull::Front));
                }
            }
        }
        let (targets, readback, color_view) = self.attachments(output)?;
        let upload = t0.elapsed();

        // The mesh pass, then the overlay's passes (strokes), in one encoder.
        let t1 = Instant::now();
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("inkshade frame"),
            });
        let pipelines = [false, true].map(|t| self.pipelines.get(&key(t, plan.cull)));
        let redraw_pipelines = [false, true].map(|t| self.pipelines.get(&key(t, Cull::Front)));
        let pass = MeshPass {
            targets,
            color_view,
            background: opts.background,
            frame_bind_group: &self.pipelines.frame_bind_group,
            mesh,
            index_buffer: &index_buffer,
        };
        pass.encode(&mut encoder, &plan, pipelines, redraw_pipelines);
        if let Some(o) = overlay {
            let ctx = OverlayContext {
                device: &self.device,
                queue: &self.queue,
                color_format: format,
                depth_format: DEPTH_FORMAT,
                sample_count: samples,
                width,
                height,
                camera,
                color_view,
                depth_view: &targets.depth_view,
                frame_layout: &self.pipelines.frame_layout,
                frame_bind_group: &self.pipelines.frame_bind_group,
            };
            o.encode(&ctx, &mut encoder)?;
        }
        // Over an opaque background every pixel is opaque (the surface writes alpha 1, and
        // "over" and MSAA resolves of opaque pixels stay opaque), so nothing is premultiplied.
        let premultiplied = opts.background[3] < 1.0;
        let (image, render, read) = self.finish(encoder, readback, premultiplied, t1)?;
        let report = FrameReport {
            timings: FrameTimings {
                upload,
                cull: plan.time,
                render,
                readback: read,
            },
            samples,
            culled: plan.cull == Cull::Back,
            hole_redraw: plan.rects(),
            drawn_triangles: plan.sent,
        };
        Ok((image, report))
    }
}

/// The mesh pass of a frame: clear to the background, the main draw, and the redraws of back
/// faces inside their rectangles.
struct MeshPass<'a> {
    targets: &'a Targets,
    /// The single-sample colour image (the MSAA resolve target).
    color_view: &'a wgpu::TextureView,
    background: [f32; 4],
    frame_bind_group: &'a wgpu::BindGroup,
    mesh: &'a GpuMesh,
    index_buffer: &'a wgpu::Buffer,
}

impl MeshPass<'_> {
    /// Records the pass of `plan` with `pipelines` for the main draw and `redraw` for the
    /// redraws, each indexed by "textured".
    fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        plan: &DrawPlan,
        pipelines: [Option<&wgpu::RenderPipeline>; 2],
        redraw: [Option<&wgpu::RenderPipeline>; 2],
    ) {
        let [r, g, b, a] = self.background.map(|c| c as f64);
        let clear = wgpu::Color {
            r: r * a,
            g: g * a,
            b: b * a,
            a,
        };
        let (view, resolve_target) = match &self.targets.msaa_view {
            Some(msaa) => (msaa, Some(self.color_view)),
            None => (self.color_view, None),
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
                view: &self.targets.depth_view,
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
        pass.set_bind_group(0, self.frame_bind_group, &[]);
        pass.set_vertex_buffer(0, self.mesh.vertices.slice(..));
        pass.set_index_buffer(self.index_buffer.slice(..), wgpu::IndexFormat::Uint32);
        draw_ranges(&mut pass, self.mesh, pipelines, &plan.main);
        // Where a hole may show the inside, the back faces that culling dropped.
        for r in &plan.redraw {
            let [x0, y0, x1, y1] = r.rect;
            pass.set_scissor_rect(x0, y0, x1 - x0, y1 - y0);
            draw_ranges(&mut pass, self.mesh, redraw, &r.ranges);
        }
    }
}

/// Draws the index `ranges` of each of `mesh`'s draws with the pipeline for its kind
/// (`pipelines[textured]`), binding each pipeline and material once.
fn draw_ranges(
    pass: &mut wgpu::RenderPass<'_>,
    mesh: &GpuMesh,
    pipelines: [Option<&wgpu::RenderPipeline>; 2],
    ranges: &Ranges,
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
