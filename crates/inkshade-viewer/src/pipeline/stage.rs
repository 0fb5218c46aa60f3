//! What the lines thread hands the render workers ([`Stage`]), and a render worker as the lines
//! thread sees it ([`Worker`]).

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc::Sender;

use inkshade_core::camera::Camera;
use inkshade_core::stroke::StrokeMesh;
use inkshade_core::topology::{HoleCaps, Prepared};
use inkshade_gpu::StrokeDepth;

use super::messages::{FrameRequest, ModelInfo};
use crate::stats::FrameInfo;

/// From the lines thread to a render worker.
pub(super) enum Stage {
    /// A loaded model, its hole patches (for culling an open mesh), and what to report.
    Model(Arc<Prepared>, Option<HoleCaps>, ModelInfo),
    /// A model failed to load (the first worker reports it).
    Failed(String),
    /// A frame whose lines are done.
    Frame(Box<LinesDone>),
    /// A frame whose lines failed: its `seq` and why.
    FrameFailed(u64, String),
}

/// A frame whose lines are done, on its way to the render thread.
pub(super) struct LinesDone {
    /// What was asked for.
    pub req: Box<FrameRequest>,
    /// The camera, for the current model.
    pub camera: Camera,
    /// The strokes of each line set in drawing order, with its depth test (empty when lines
    /// are off).
    pub strokes: Vec<(StrokeMesh, StrokeDepth)>,
    /// Warnings of the line pass (a set that selected nothing), shown once each.
    pub warnings: Vec<String>,
    /// Counts and stage times so far.
    pub info: FrameInfo,
}

/// A render worker as the lines thread sees it.
pub(super) struct Worker {
    /// Where its stages go.
    pub stages: Sender<Stage>,
    /// False once a second worker has retired (it could not upload a model); frames then go to
    /// the others. The first worker never retires.
    pub alive: Arc<AtomicBool>,
}
