//! `inkshade view`: the interactive viewer.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, ValueEnum};
use inkshade_viewer::ViewerError;

use crate::gpu::{self, StartError};
use crate::model::DEFAULT_MODEL;
use crate::render_args::RenderArgs;

/// Arguments of `inkshade view`.
#[derive(Args, Debug)]
pub struct ViewCmd {
    /// A model file or built-in. Default: knot. Drop another file on the window to load it.
    #[arg(value_name = "MODEL")]
    pub model: Option<String>,
    /// Window size in pixels: `WxH`, or one number for a square.
    #[arg(long, value_name = "WxH", default_value = "1280x800", value_parser = crate::args::size)]
    pub window: (u32, u32),
    /// Render this many frames, save --screenshot and exit (a headless smoke test under Xvfb).
    #[arg(long, value_name = "N")]
    pub frames: Option<u32>,
    /// Where --frames saves its screenshot, and the screenshot button's default path.
    #[arg(long, value_name = "OUT.png")]
    pub screenshot: Option<PathBuf>,
    /// Take screenshots at the window's view size instead of --size.
    #[arg(long)]
    pub screenshot_at_window_size: bool,
    /// Orbit 2 degrees every frame.
    #[arg(long)]
    pub spin: bool,
    /// Print frame time, triangles, line edges and strokes once a second.
    #[arg(long)]
    pub stats: bool,
    /// Render devices drawing alternate frames: 1 or 2. Default: 2 on a software rasterizer
    /// (lavapipe, llvmpipe), where one frame's rasterizing then overlaps the next frame's
    /// single-threaded vertex work, and 1 on a GPU. Two hold two copies of the mesh.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=2))]
    pub renderers: Option<u32>,
    /// How the window is presented.
    #[arg(long, value_enum, default_value_t = PresentArg::Auto)]
    pub present: PresentArg,
    /// The starting style and camera (`--size` is the screenshot size).
    #[command(flatten)]
    pub render: RenderArgs,
}

/// `--present`: how the viewer's window gets its pixels on screen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PresentArg {
    /// `software` on a software rasterizer (lavapipe, llvmpipe), `surface` on a GPU.
    Auto,
    /// The wgpu surface.
    Surface,
    /// Composed on the CPU and presented by softbuffer (MIT-SHM on X11): on a software
    /// rasterizer it saves two full-window copies a frame.
    Software,
}

impl From<PresentArg> for inkshade_viewer::Present {
    fn from(p: PresentArg) -> Self {
        match p {
            PresentArg::Auto => Self::Auto,
            PresentArg::Surface => Self::Surface,
            PresentArg::Software => Self::Software,
        }
    }
}

/// Runs `inkshade view`.
pub fn run(cmd: &ViewCmd) -> Result<()> {
    let style = cmd.render.style()?;
    cmd.render.warn_unused(&style, true);
    let up = cmd.render.camera.up_choice(&style);
    inkshade_viewer::run(inkshade_viewer::ViewerOptions {
        model: cmd.model.clone().unwrap_or_else(|| DEFAULT_MODEL.into()),
        style,
        camera: cmd.render.camera.params()?,
        up,
        background: cmd.render.background.to_array(),
        frames: cmd.frames,
        screenshot: cmd.screenshot.clone(),
        screenshot_size: (!cmd.screenshot_at_window_size).then_some(cmd.render.size),
        spin: cmd.spin,
        stats: cmd.stats,
        size: cmd.window,
        panel: true,
        backend: gpu::backend_choice(cmd.render.backend),
        renderers: cmd.renderers,
        present: cmd.present.into(),
        load_options: crate::model::load_options(),
    })
    .map_err(|e| match e {
        // No renderer, or no device for the window: say what to install.
        ViewerError::Gpu(_) | ViewerError::Surface(_) => {
            StartError::new(e, cmd.render.backend).into()
        }
        e => anyhow::Error::new(e),
    })
}
