//! wgpu renderer of inkshade: the paper's toon illumination model (and its Phong baseline) on
//! a mesh, read back as an sRGB RGBA8 image, or drawn into a host's own texture.
//!
//! The stages, one file each: `device` (backend and adapter), `tuning` (the raster policy),
//! `gpu_mesh` (upload), `cull` (which faces and triangles a frame draws), `pipelines`,
//! `targets` (render targets and readback), `overlay` and `strokes` (the stroke layer), and
//! `renderer` (the frame).
//!
//! ```no_run
//! use inkshade_core::{Camera, CameraParams, ShadingParams};
//! use inkshade_gpu::{FrameOptions, GpuOptions, Renderer, ViewTarget};
//! # fn demo(mesh: &inkshade_core::Mesh) -> Result<(), inkshade_gpu::GpuError> {
//! let mut renderer = Renderer::new(&GpuOptions::default())?;
//! println!("{}", renderer.adapter_summary());
//! let gpu_mesh = renderer.upload(mesh)?;
//! let opts = FrameOptions::default();
//! let bounds = gpu_mesh.bounds().unwrap_or(inkshade_core::Aabb {
//!     min: glam::Vec3::splat(-1.0),
//!     max: glam::Vec3::splat(1.0),
//! });
//! let camera = Camera::frame(bounds, &CameraParams::default(), opts.width, opts.height);
//! let frame = renderer.render(&gpu_mesh, &camera, &ShadingParams::default(), &opts)?;
//! let image = &frame.image;
//! assert_eq!(image.rgba8.len(), (image.width * image.height * 4) as usize);
//! println!("{:?} with {} samples", frame.report.timings.total(), frame.report.samples);
//!
//! // A host with its own device draws into its own texture, without a readback.
//! # let (device, queue) = (renderer.device().clone(), renderer.queue().clone());
//! let mut embedded = Renderer::from_device(device.clone(), queue, &GpuOptions::default())?;
//! let gpu_mesh = embedded.upload(mesh)?;
//! let texture = device.create_texture(&wgpu::TextureDescriptor {
//!     label: Some("host texture"),
//!     size: wgpu::Extent3d { width: opts.width, height: opts.height, depth_or_array_layers: 1 },
//!     mip_level_count: 1,
//!     sample_count: 1,
//!     dimension: wgpu::TextureDimension::D2,
//!     format: wgpu::TextureFormat::Bgra8UnormSrgb,
//!     usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
//!     view_formats: &[],
//! });
//! let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
//! let target = ViewTarget { view: &view, format: texture.format() };
//! let report = embedded.render_to_view(
//!     target, &gpu_mesh, &camera, &ShadingParams::default(), &opts, None,
//! )?;
//! assert!(report.drawn_triangles[0] <= gpu_mesh.triangle_count());
//! # Ok(()) }
//! ```
#![warn(missing_docs)]

mod cull;
mod device;
mod error;
mod gpu_mesh;
mod memory;
mod overlay;
mod pipelines;
mod renderer;
mod strokes;
mod targets;
mod tuning;

pub use device::{BackendChoice, GpuOptions, adapter_rank, backends, is_software};
pub use error::GpuError;
pub use gpu_mesh::GpuMesh;
pub use inkshade_core::color::{linear_to_srgb, srgb_to_linear};
pub use overlay::{Overlay, OverlayContext};
pub use renderer::{Frame, FrameOptions, FrameReport, FrameTimings, Renderer, ViewTarget, WarmUp};
pub use strokes::StrokeDepth;
pub use targets::{COLOR_FORMAT, DEPTH_FORMAT, Image};
pub use tuning::{Present, RasterTuning, TUNING_ENV};
/// The wgpu version this crate uses, for [`Overlay`] implementations.
pub use wgpu;

/// The WGSL sources of the renderer, by file name (for validation and tools).
pub const SHADERS: &[(&str, &str)] = &[
    ("mesh.wgsl", include_str!("shaders/mesh.wgsl")),
    ("stroke.wgsl", include_str!("shaders/stroke.wgsl")),
    ("composite.wgsl", include_str!("shaders/composite.wgsl")),
];
