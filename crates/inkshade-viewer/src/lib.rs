//! `inkshade view`: an interactive viewer for the cartoon renderer.
//!
//! A winit window with an egui side panel holding every shading and line parameter; the 3D view
//! is rendered offscreen by [`inkshade_gpu::Renderer`] and shown in the central area. The camera
//! orbits with the left mouse button, pans with the right or middle button and zooms with the
//! wheel; `F` frames the model, `R` resets the view, `Tab` hides the panel. Lines are recomputed
//! from the current camera every frame (the paper's object-space silhouettes, Eq. 6).
//!
//! Work is split over threads so that each stage overlaps the others: the UI thread (events,
//! egui, presenting), a lines thread (silhouette extraction, chaining, stroke widths and
//! tessellation for frame `k + 1`) and a render worker (the GPU frame `k`, read back). On a
//! software rasterizer two render workers, each with its own device, take frames in turn. See
//! `pipeline/mod.rs`. On a software rasterizer the window itself is composed on the CPU and
//! presented through softbuffer ([`Present`], `present/mod.rs`).
//!
//! ```no_run
//! use inkshade_viewer::{ViewerOptions, run};
//! let opts = ViewerOptions {
//!     model: "knot".into(),
//!     ..ViewerOptions::default()
//! };
//! run(opts)?;
//! # Ok::<(), inkshade_viewer::ViewerError>(())
//! ```
#![warn(missing_docs)]

mod app;
mod command;
mod error;
mod gfx;
mod model;
mod options;
mod orbit;
mod panel;
mod pipeline;
mod present;
mod snapshot;
mod stats;

pub use error::ViewerError;
pub use inkshade_core::io::LoadOptions;
pub use options::{Present, ViewerOptions};
pub use snapshot::write_png_atomic;

/// Opens the viewer window and runs until it is closed (or, with
/// [`ViewerOptions::frames`], until that many frames are rendered and the screenshot is saved).
///
/// Must be called from the main thread (winit's rule). Problems with the model or a style file
/// are shown in the window and never end the viewer; only problems that leave nothing to show
/// are returned.
///
/// # Errors
/// [`ViewerError::Options`] for bad options, [`ViewerError::EventLoop`] /
/// [`ViewerError::Window`] when no window can be opened (no display: set `DISPLAY`, or run under
/// `xvfb-run`), [`ViewerError::Surface`] when wgpu cannot present to it, [`ViewerError::Gpu`]
/// when the renderer cannot start, and in `frames` mode [`ViewerError::Smoke`] when the model
/// fails to load or the screenshot cannot be written.
pub fn run(opts: ViewerOptions) -> Result<(), ViewerError> {
    app::run(opts)
}
