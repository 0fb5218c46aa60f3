//! The lines thread: loads and prepares models, and for every frame makes the camera and (when
//! lines are on) the strokes, then hands the frame to a render worker ([`super::route`]).

use std::sync::Arc;
use std::sync::mpsc::Receiver;
use std::time::Instant;

use inkshade_core::line_sets::LineSetPass;
use inkshade_core::mesh::Aabb;
use inkshade_core::stroke::StrokeMesh;
use inkshade_core::topology::{HoleCaps, Prepared};
use inkshade_gpu::StrokeDepth;

use super::messages::{FrameRequest, Job, ModelInfo};
use super::route::route;
use super::stage::{LinesDone, Stage, Worker};
use crate::model::{catch_panic, load_model};
use crate::stats::FrameInfo;

pub(super) fn lines_thread(
    jobs: Receiver<Job>,
    workers: Receiver<Vec<Worker>>,
    recycled: Receiver<StrokeMesh>,
) {
    // The workers arrive once the renderer is up; a model loads meanwhile.
    let mut workers = Lazy::Waiting(workers);
    let mut turn = 0;
    let mut model: Option<Arc<Prepared>> = None;
    let mut linework = LineSetPass::new();
    let mut spare: Vec<StrokeMesh> = Vec::new();
    while let Ok(job) = jobs.recv() {
        let stage = match job {
            Job::Load(spec, options, smooth) => match load_model(&spec, &options) {
                Ok(mut m) => {
                    // Shading normals smoothed as the starting style asks (what `inkshade
                    // render` does with the same style); a refused radius keeps the normals.
                    if smooth > 0.0
                        && let Err(e) = inkshade_core::normal_smoothing::smooth_normals(
                            &mut m.prepared.mesh,
                            smooth,
                        )
                    {
                        m.warnings.push(format!("smooth_shading not applied: {e}"));
                    }
                    let bounds = m.prepared.mesh.bounds().unwrap_or(Aabb {
                        min: glam::Vec3::splat(-1.0),
                        max: glam::Vec3::splat(1.0),
                    });
                    let auto_up = inkshade_core::up_axis::resolve(
                        inkshade_core::up_axis::UpChoice::Auto,
                        inkshade_core::up_axis::Source::from_format_name(&m.format),
                        &m.prepared.mesh,
                    );
                    let info = ModelInfo {
                        auto_up,
                        frame_points: Arc::new(inkshade_core::framing::used_positions(
                            &m.prepared.mesh,
                        )),
                        spec: m.spec,
                        triangles: m.prepared.mesh.triangle_count(),
                        vertices: m.prepared.mesh.vertex_count(),
                        bounds,
                        warnings: m.warnings,
                        load_time: m.load_time,
                    };
                    let caps = if m.prepared.report.is_closed() {
                        None
                    } else {
                        // Only a speed-up: a bug here must not lose the model.
                        let build = std::panic::AssertUnwindSafe(|| HoleCaps::build(&m.prepared));
                        std::panic::catch_unwind(build).ok().and_then(Result::ok)
                    };
                    let prepared = Arc::new(m.prepared);
                    model = Some(prepared.clone());
                    // Buffers sized for the old model are dropped with it.
                    linework = LineSetPass::new();
                    Stage::Model(prepared, caps, info)
                }
                Err(e) => Stage::Failed(e),
            },
            Job::Frame(req) => {
                while let Ok(m) = recycled.try_recv() {
                    spare.push(m);
                }
                frame_lines(req, model.as_deref(), &mut linework, &mut spare)
            }
        };
        let Some(workers) = workers.get() else {
            // The renderer did not start (the UI has been told): nothing will be drawn.
            continue;
        };
        if !route(workers, stage, &mut turn) {
            return;
        }
    }
}

/// The render workers, once the render thread has made them.
enum Lazy {
    Waiting(Receiver<Vec<Worker>>),
    Ready(Vec<Worker>),
}

impl Lazy {
    /// The workers, waiting for them the first time; `None` when the renderer failed.
    fn get(&mut self) -> Option<&[Worker]> {
        if let Lazy::Waiting(rx) = self {
            *self = Lazy::Ready(rx.recv().unwrap_or_default());
        }
        match self {
            Lazy::Ready(w) if !w.is_empty() => Some(w),
            _ => None,
        }
    }
}

/// The lines half of a frame: the camera, then (when lines are on) the strokes for it.
fn frame_lines(
    req: Box<FrameRequest>,
    model: Option<&Prepared>,
    linework: &mut LineSetPass,
    spare: &mut Vec<StrokeMesh>,
) -> Stage {
    let Some(model) = model else {
        return Stage::FrameFailed(req.seq, "no model is loaded".to_owned());
    };
    let Some(bounds) = model.mesh.bounds() else {
        return Stage::FrameFailed(req.seq, "the model has no triangles".to_owned());
    };
    let camera = req.orbit.camera(bounds, req.width, req.height);
    let mut info = FrameInfo {
        triangles: model.mesh.triangle_count(),
        msaa: req.style.shading.aa.msaa(),
        ..FrameInfo::default()
    };
    let strokes: Vec<(StrokeMesh, StrokeDepth)> = if req.style.lines.enabled {
        let t0 = Instant::now();
        let result = catch_panic("lines", || {
            linework
                .frame(
                    &model.mesh,
                    &model.topology,
                    &camera,
                    &req.style.shading,
                    &req.style.lines,
                )
                .map(|sets| {
                    sets.iter()
                        .map(|set| {
                            // Copy into a recycled mesh: no allocation once the buffers have
                            // grown.
                            let m = &set.geometry;
                            let mut out = spare.pop().unwrap_or_default();
                            out.clear();
                            out.vertices.extend_from_slice(&m.vertices);
                            out.indices.extend_from_slice(&m.indices);
                            (out, StrokeDepth::for_set(set.visibility))
                        })
                        .collect::<Vec<_>>()
                })
                .map_err(|e| e.to_string())
        });
        match result {
            Ok(Ok(m)) => {
                let s = linework.stats();
                info.line_edges = s.edges;
                info.strokes = s.strokes;
                info.stroke_triangles = s.triangles;
                info.lines = t0.elapsed();
                m
            }
            Ok(Err(e)) => return Stage::FrameFailed(req.seq, format!("lines: {e}")),
            Err(e) => {
                // State after a panic is unknown: start the line buffers afresh.
                *linework = LineSetPass::new();
                return Stage::FrameFailed(req.seq, e);
            }
        }
    } else {
        Vec::new()
    };
    Stage::Frame(Box::new(LinesDone {
        req,
        camera,
        strokes,
        warnings: linework.take_warnings(),
        info,
    }))
}
