//! What the UI and the pipeline send each other: [`Job`]s in, [`Event`]s out.

use std::path::PathBuf;
use std::time::Duration;

use inkshade_core::mesh::Aabb;
use inkshade_core::style::Style;
use inkshade_gpu::Image;

use crate::orbit::Orbit;
use crate::stats::FrameInfo;

/// What a frame is for.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Purpose {
    /// Shown in the window.
    View,
    /// Written to this PNG (at the request's size), not shown.
    Screenshot(PathBuf),
}

/// One frame to make.
#[derive(Clone, Debug)]
pub(crate) struct FrameRequest {
    /// Increasing id, echoed back.
    pub seq: u64,
    /// The camera state; the lines thread turns it into a [`Camera`](inkshade_core::camera::Camera) for the current model.
    pub orbit: Orbit,
    /// Image size in pixels.
    pub width: u32,
    /// Image size in pixels.
    pub height: u32,
    /// Shading and lines.
    pub style: Style,
    /// Linear RGBA background.
    pub background: [f32; 4],
    /// View or screenshot.
    pub purpose: Purpose,
}

/// Work for the pipeline.
pub(crate) enum Job {
    /// Load and prepare a model (path or built-in) with these loader limits, replacing the
    /// current one on success.
    Load(String, Box<inkshade_core::io::LoadOptions>, f32),
    /// Make a frame.
    Frame(Box<FrameRequest>),
}

/// A model that arrived at the render thread.
#[derive(Clone, Debug)]
pub(crate) struct ModelInfo {
    /// The path or built-in name.
    pub spec: String,
    /// Triangles after preparation.
    pub triangles: usize,
    /// Vertices after preparation.
    pub vertices: usize,
    /// Bounds.
    pub bounds: Aabb,
    /// The up axis `auto` gives this model, and why.
    pub auto_up: inkshade_core::up_axis::UpDecision,
    /// The positions of the vertices triangles use: what the camera frames.
    pub frame_points: std::sync::Arc<Vec<glam::Vec3>>,
    /// Loader warnings.
    pub warnings: Vec<String>,
    /// Load, prepare and upload.
    pub load_time: Duration,
}

/// A finished frame.
pub(crate) struct FrameDone {
    /// The image, for [`Purpose::View`] (`None` for a screenshot).
    pub image: Option<Image>,
    /// Where a screenshot went.
    pub saved: Option<PathBuf>,
    /// Counts and stage times.
    pub info: FrameInfo,
    /// The request's [`FrameRequest::seq`]: with two render workers frames can finish out of
    /// order.
    pub seq: u64,
}

/// What the pipeline reports to the UI.
pub(crate) enum Event {
    /// The renderer is up, on this adapter, with this many render workers (1 or 2).
    Ready {
        /// [`inkshade_gpu::Renderer::adapter_summary`].
        adapter: String,
        /// Render workers, each with its own device, taking frames in turn.
        workers: u32,
    },
    /// Something the user should know that changes nothing on screen.
    Notice(String),
    /// The renderer cannot start; nothing will be drawn.
    Fatal(String),
    /// A model is loaded and uploaded.
    ModelLoaded(ModelInfo),
    /// A model failed to load; the previous one stays.
    ModelFailed(String),
    /// A frame finished, or failed with a message (`seq` first).
    Frame(Result<Box<FrameDone>, (u64, String)>),
}
