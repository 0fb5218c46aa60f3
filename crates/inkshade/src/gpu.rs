//! Starting the GPU renderer, for every command that renders (`render`, `compare`,
//! `turntable`, `bench`, `view`): the wgpu options from `--backend`, the renderer (on its own
//! thread where that overlaps with loading the model), the adapter line commands print, and
//! what to install when no renderer starts.
//!
//! The GPU crate's errors say what failed; the fixes a user can make (the packages to install,
//! the `--backend` flag) are command-line advice, added here.

use std::fmt;
use std::time::{Duration, Instant};

use anyhow::{Result, bail};
use inkshade_core::style::Style;
use inkshade_gpu::{BackendChoice, GpuOptions, Renderer, WarmUp};

use crate::render_args::BackendArg;
use crate::scene::View;

/// The wgpu backend for `--backend`.
pub fn backend_choice(backend: BackendArg) -> BackendChoice {
    match backend {
        BackendArg::Auto => BackendChoice::Auto,
        BackendArg::Vulkan => BackendChoice::Vulkan,
        BackendArg::Gl => BackendChoice::Gl,
    }
}

/// The wgpu options for `--backend`.
pub fn gpu_options(backend: BackendArg) -> GpuOptions {
    let mut o = GpuOptions::default();
    o.backend = Some(backend_choice(backend));
    o
}

/// What a user can do when no renderer starts on `backend`: install a software rasterizer, or
/// try the other backend.
pub fn install_hint(backend: BackendArg) -> String {
    let other = match backend {
        BackendArg::Gl => "--backend vulkan",
        BackendArg::Auto | BackendArg::Vulkan => "--backend gl",
    };
    format!(
        "to render without a GPU, install a software rasterizer: `apt-get install -y \
         mesa-vulkan-drivers libvulkan1` (Vulkan, lavapipe) or `apt-get install -y libegl1 \
         libegl-mesa0 libgl1-mesa-dri` (OpenGL, llvmpipe); or try `{other}`"
    )
}

/// A renderer that did not start, with [`install_hint`]. Displayed as the whole cause chain,
/// then the hint, so the advice ends the message.
#[derive(Debug)]
pub struct StartError {
    error: Box<dyn std::error::Error + Send + Sync>,
    backend: BackendArg,
}

impl StartError {
    /// `error` (why the renderer, or the viewer's device, did not start) on `backend`.
    pub fn new(
        error: impl Into<Box<dyn std::error::Error + Send + Sync>>,
        backend: BackendArg,
    ) -> Self {
        Self {
            error: error.into(),
            backend,
        }
    }
}

impl fmt::Display for StartError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.error)?;
        let mut cause = self.error.source();
        while let Some(c) = cause {
            write!(f, ": {c}")?;
            cause = c.source();
        }
        write!(f, "; {}", install_hint(self.backend))
    }
}

impl std::error::Error for StartError {}

/// Creates the renderer for `backend`.
///
/// # Errors
/// When no adapter opens a device: the message says what to install ([`install_hint`]).
pub fn start(backend: BackendArg) -> Result<Renderer> {
    Renderer::new(&gpu_options(backend)).map_err(|e| StartError::new(e, backend).into())
}

/// The one line about the adapter that commands print (`render --timings`, `bench`).
pub fn adapter_summary(renderer: &Renderer) -> String {
    renderer.adapter_summary()
}

/// A renderer being started on its own thread, so that adapter and device creation and the
/// shader compilation of the first frame overlap with loading the model.
///
/// Dropping it waits for the thread: a command that fails while the device is still being
/// created (a broken model, a bad texture) must not exit while the driver is mid-start, which
/// crashes Mesa's exit handlers (a segfault after the error message).
pub struct GpuStart {
    handle: Option<std::thread::JoinHandle<Result<(Renderer, Duration)>>>,
}

impl Drop for GpuStart {
    fn drop(&mut self) {
        if let Some(h) = self.handle.take() {
            // The renderer (or its error) is not wanted: only its thread's end is.
            let _ = h.join();
        }
    }
}

impl GpuStart {
    /// Starts the renderer for `backend` and warms it up for frames of `style` and `view` (an
    /// untextured mesh that is not declared closed: the commonest case; other meshes compile
    /// their pipeline at the first frame as before).
    pub fn spawn(backend: BackendArg, style: &Style, view: &View) -> Self {
        let params = style.shading.clone();
        let kind = WarmUp {
            ortho: view.camera.ortho,
            strokes: style.lines.enabled,
            surface: view.surface,
            ..WarmUp::default()
        };
        let handle = std::thread::spawn(move || {
            let t = Instant::now();
            let mut renderer = start(backend)?;
            let init = t.elapsed();
            // Only a speed-up: a failure here shows again, with its context, at the real frame.
            let _ = renderer.warm_up(&params, &kind);
            Ok((renderer, init))
        });
        Self {
            handle: Some(handle),
        }
    }

    /// Waits for the renderer; also returns how long instance, adapter and device took.
    ///
    /// # Errors
    /// When no adapter opens a device (the message says what to install).
    pub fn join(mut self) -> Result<(Renderer, Duration)> {
        match self.handle.take().map(std::thread::JoinHandle::join) {
            Some(Ok(r)) => r,
            _ => {
                bail!("the renderer thread stopped unexpectedly; run again with --backend gl")
            }
        }
    }
}

/// Why frames of `style` get no MSAA on `renderer` although the style asks for it, or `None`
/// when they get what they ask for.
pub fn msaa_dropped(renderer: &Renderer, style: &Style) -> Option<String> {
    let aa = style.shading.aa;
    let lines = style.lines.enabled;
    if !aa.msaa() || renderer.sample_count_for(aa, lines) > 1 {
        return None;
    }
    Some(if renderer.is_gl() && lines {
        "the GL backend draws frames with lines without MSAA (a driver limit, see the README); \
         use --backend vulkan for 4x MSAA"
            .to_owned()
    } else {
        "this adapter has no 4x MSAA for the colour format; frames are drawn single-sampled"
            .to_owned()
    })
}
