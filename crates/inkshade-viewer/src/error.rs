//! The viewer's error type.

use std::path::PathBuf;

/// Why the viewer could not start or finish.
#[derive(Debug, thiserror::Error)]
pub enum ViewerError {
    /// An option is out of range.
    #[error("invalid viewer option: {0}")]
    Options(String),
    /// winit could not connect to the display.
    #[error(
        "cannot open a window: {0} (is a display available? set DISPLAY, unset WAYLAND_DISPLAY \
         to use X11, or run under `xvfb-run -a`)"
    )]
    EventLoop(String),
    /// The window could not be created.
    #[error("cannot create the viewer window: {0}")]
    Window(String),
    /// wgpu cannot draw into the window.
    #[error("cannot draw into the window with wgpu: {0}")]
    Surface(String),
    /// The renderer failed to start or to render.
    #[error("renderer: {0}")]
    Gpu(#[from] inkshade_gpu::GpuError),
    /// A PNG could not be written.
    #[error("{path}: cannot write the PNG: {message}")]
    Png {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Smoke-test mode (`frames`) failed: the model did not load, or the screenshot failed.
    #[error("smoke test: {0}")]
    Smoke(String),
}
