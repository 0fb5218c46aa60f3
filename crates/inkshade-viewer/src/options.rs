//! [`ViewerOptions`], everything the viewer starts with, and [`Present`], how it presents.

use std::path::PathBuf;

use inkshade_core::camera::CameraParams;
use inkshade_core::io::LoadOptions;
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
    /// Where the camera starts, and where `R` returns to (its `up` is replaced by
    /// [`ViewerOptions::up`] resolved for each model; with no distance and look-at point the
    /// model is framed on its projected outline). Default: [`CameraParams::default`].
    pub camera: CameraParams,
    /// The models' up axis, or `auto` for each file's convention. Default: auto.
    pub up: inkshade_core::up_axis::UpChoice,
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
    /// and lavapipe's upload over the X socket.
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
            up: inkshade_core::up_axis::UpChoice::Auto,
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
