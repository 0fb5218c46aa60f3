//! Offscreen wgpu renderer of inkshade: the paper's toon illumination model (and its Phong
//! baseline) on a mesh, read back as an sRGB RGBA8 image.
//!
//! ```no_run
//! use inkshade_core::{Camera, CameraParams, ShadingParams};
//! use inkshade_gpu::{FrameOptions, GpuOptions, Renderer};
//! # fn demo(mesh: &inkshade_core::Mesh) -> Result<(), inkshade_gpu::GpuError> {
//! let mut renderer = Renderer::new(&GpuOptions::default())?;
//! let gpu_mesh = renderer.upload(mesh)?;
//! let opts = FrameOptions::default();
//! let bounds = gpu_mesh.bounds().unwrap_or(inkshade_core::Aabb {
//!     min: glam::Vec3::splat(-1.0),
//!     max: glam::Vec3::splat(1.0),
//! });
//! let camera = Camera::frame(bounds, &CameraParams::default(), opts.width, opts.height);
//! let image = renderer.render(&gpu_mesh, &camera, &ShadingParams::default(), &opts)?;
//! assert_eq!(image.rgba8.len(), (image.width * image.height * 4) as usize);
//! # Ok(()) }
//! ```
#![warn(missing_docs)]

mod clusters;
mod error;
mod gpu_mesh;
mod memory;
mod renderer;
mod strokes;

pub use error::GpuError;
pub use gpu_mesh::GpuMesh;
pub use inkshade_core::color::{linear_to_srgb, srgb_to_linear};
pub use renderer::{
    BackendChoice, COLOR_FORMAT, DEPTH_FORMAT, FrameOptions, FrameTimings, GpuOptions, Image,
    Overlay, OverlayContext, Renderer, WarmUp, adapter_rank, backends,
};
pub use strokes::StrokeDepth;
/// The wgpu version this crate uses, for [`Overlay`] implementations.
pub use wgpu;

/// The WGSL sources of the renderer, by file name (for validation and tools).
pub const SHADERS: &[(&str, &str)] = &[
    ("mesh.wgsl", include_str!("shaders/mesh.wgsl")),
    ("stroke.wgsl", include_str!("shaders/stroke.wgsl")),
    ("composite.wgsl", include_str!("shaders/composite.wgsl")),
];
