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
mod orbit;
mod panel;
mod pipeline;
mod present;
mod snapshot;
mod stats;

use std::path::PathBuf;

pub use error::ViewerError;
pub use snapshot::write_png_atomic;

use inkshade_core::camera::CameraParams;
pub use inkshade_core::io::LoadOptions;
use inkshade_core::style::Style;
use inkshade_gpu::BackendChoice;

/// Everything `inkshade view` needs to start.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewerOptions {
    /// A model file (.obj, .ply, .stl, .gltf, .glb) or a built-in name (`knot`, `sphere:64`,
    /// ...). Default: `"knot"`.
    pub model: String,
    /// The style the viewer starts with (shading and lines); the panel edits a copy.
    /// Default: [`Style::default`] with lines turned on.
    pub style: Style,
    /// Where the camera starts, and where `R` returns to. Default: [`CameraParams::default`].
    pub camera: CameraParams,
    /// Background colour, linear RGBA (straight alpha). Default: opaque white.
    pub background: [f32; 4],
    /// Smoke-test mode: render this many 3D frames, save [`ViewerOptions::screenshot`] (if
    /// set) and exit. `None` runs until the window is closed. Default: `None`.
    pub frames: Option<u32>,
    /// Where `frames` mode saves its screenshot (PNG), and the default path of the panel's
    /// screenshot button. Default: `None` (the button uses `inkshade-view.png`).
    pub screenshot: Option<PathBuf>,
    /// Size of the screenshot in pixels; `None` uses the 3D view's size. Default: `None`.
    pub screenshot_size: Option<(u32, u32)>,
    /// Turn the camera 2° about the vertical axis every frame. Default: false.
    pub spin: bool,
    /// Print frame time, triangles, line edges and strokes to stderr once a second.
    /// Default: false.
    pub stats: bool,
    /// Inner size of the window in physical pixels (width, height), each at least 64.
    /// Default: `(1280, 800)`.
    pub size: (u32, u32),
    /// Show the side panel at start (`Tab` toggles it). Default: true.
    pub panel: bool,
    /// The wgpu backend, for both the window and the renderer. Default:
    /// [`BackendChoice::Auto`].
    pub backend: BackendChoice,
    /// Render workers, each with its own device, drawing alternate frames: 1 or 2. `None`
    /// picks 2 on a software rasterizer (lavapipe, llvmpipe), where one frame's rasterizing
    /// then overlaps the next frame's single-threaded vertex work, and 1 on a GPU. Two workers
    /// hold two copies of the mesh. Default: `None`.
    pub renderers: Option<u32>,
    /// How the window is presented. Default: [`Present::Auto`].
    pub present: Present,
    /// Loader limits and whether a model may read files outside its folder, for every model
    /// the viewer loads. Default: [`LoadOptions::default`].
    pub load_options: LoadOptions,
}

/// How the viewer's window gets its pixels on screen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Present {
    /// [`Present::Software`] when the best adapter is a software rasterizer (lavapipe,
    /// llvmpipe), else [`Present::Surface`]; a software path that cannot start falls back to
    /// the surface.
    #[default]
    Auto,
    /// The wgpu surface: the window's device copies the view and egui's cached layers into
    /// the swapchain and presents it.
    Surface,
    /// softbuffer: egui's layers are drawn on the window's device and read back when they
    /// change, and each frame is composed on the CPU, straight into a buffer that the X
    /// server reads through MIT-SHM (or a Wayland shared-memory buffer), presenting only the
    /// rectangles that changed. On a software rasterizer this skips two full-window copies
    /// and lavapipe's upload over the X socket: on the 2-core test machine the bunny at
    /// 1280x720 went from a median of 28.3 to 32.9 fps.
    Software,
}

impl Default for ViewerOptions {
    fn default() -> Self {
        let mut style = Style::default();
        style.lines.enabled = true;
        Self {
            model: "knot".to_owned(),
            style,
            camera: CameraParams::default(),
            background: [1.0; 4],
            frames: None,
            screenshot: None,
            screenshot_size: None,
            spin: false,
            stats: false,
            size: (1280, 800),
            panel: true,
            backend: BackendChoice::Auto,
            renderers: None,
            present: Present::Auto,
            load_options: LoadOptions::default(),
        }
    }
}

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
