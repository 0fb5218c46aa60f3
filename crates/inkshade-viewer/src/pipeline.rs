//! The viewer's two worker threads, so the stages of consecutive frames overlap:
//!
//! ```text
//! UI thread ──Job──▶ lines thread ──Stage──▶ render thread ──Event──▶ UI thread
//!   (egui,            (load + prepare;        (Renderer: upload,
//!    present)          Linework per frame)     GPU frame, read-back)
//! ```
//!
//! While the render thread draws frame `k`, the lines thread already extracts the silhouettes
//! of frame `k + 1` from its camera and the UI thread presents frame `k - 1`. Messages flow in
//! one direction, in order, so a frame requested after a model load always sees the new model.
//! Every `Job::Frame` produces exactly one `Event::Frame` (success or failure) so the UI can
//! count frames in flight.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::mpsc::{self, Receiver, Sender};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use inkshade_core::camera::Camera;
use inkshade_core::linework::Linework;
use inkshade_core::mesh::Aabb;
use inkshade_core::stroke::StrokeMesh;
use inkshade_core::style::Style;
use inkshade_core::topology::{HoleCaps, Prepared};
use inkshade_gpu::{
    BackendChoice, FrameOptions, GpuMesh, GpuOptions, Image, Renderer, StrokeDepth,
};

use crate::model::{catch_panic, load_model};
use crate::orbit::Orbit;
use crate::snapshot::write_png_atomic;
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
    /// The camera state; the lines thread turns it into a [`Camera`] for the current model.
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
    /// Load and prepare a model (path or built-in), replacing the current one on success.
    Load(String),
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
}

/// What the pipeline reports to the UI.
pub(crate) enum Event {
    /// The renderer is up, on this adapter.
    Ready(String),
    /// The renderer cannot start; nothing will be drawn.
    Fatal(String),
    /// A model is loaded and uploaded.
    ModelLoaded(ModelInfo),
    /// A model failed to load; the previous one stays.
    ModelFailed(String),
    /// A frame finished, or failed with a message (`seq` first).
    Frame(Result<Box<FrameDone>, (u64, String)>),
}

/// From the lines thread to the render thread.
enum Stage {
    /// A loaded model, its hole patches (for culling an open mesh), and what to report.
    Model(Arc<Prepared>, Option<HoleCaps>, ModelInfo),
    Failed(String),
    Frame(Box<LinesDone>),
    FrameFailed(u64, String),
}

/// A frame whose lines are done, on its way to the render thread.
struct LinesDone {
    req: Box<FrameRequest>,
    camera: Camera,
    strokes: Option<StrokeMesh>,
    info: FrameInfo,
}

/// The running pipeline; dropping it stops both threads.
pub(crate) struct Pipeline {
    jobs: Option<Sender<Job>>,
    /// Events for the UI, in order.
    pub events: Receiver<Event>,
    threads: Vec<JoinHandle<()>>,
}

impl Pipeline {
    /// Starts the lines and render threads; `wake` is called after every event so the UI can
    /// redraw.
    pub fn start(backend: BackendChoice, wake: impl Fn() + Send + 'static) -> Pipeline {
        let (job_tx, job_rx) = mpsc::channel::<Job>();
        let (stage_tx, stage_rx) = mpsc::channel::<Stage>();
        let (event_tx, event_rx) = mpsc::channel::<Event>();
        let (recycle_tx, recycle_rx) = mpsc::channel::<StrokeMesh>();
        let lines = std::thread::Builder::new()
            .name("inkshade-lines".into())
            .spawn(move || lines_thread(job_rx, stage_tx, recycle_rx));
        let render = std::thread::Builder::new()
            .name("inkshade-render".into())
            .spawn(move || render_thread(backend, stage_rx, event_tx, recycle_tx, wake));
        let mut threads = Vec::new();
        let mut spawn_error = None;
        for t in [lines, render] {
            match t {
                Ok(h) => threads.push(h),
                Err(e) => spawn_error = Some(e.to_string()),
            }
        }
        let events = match spawn_error {
            None => event_rx,
            Some(e) => {
                // Without both threads nothing can be drawn; say so through the event stream.
                let (tx, rx) = mpsc::channel();
                let _ = tx.send(Event::Fatal(format!("cannot start a worker thread: {e}")));
                rx
            }
        };
        Pipeline {
            jobs: Some(job_tx),
            events,
            threads,
        }
    }

    /// Queues a job. Returns false when the pipeline has stopped.
    pub fn send(&self, job: Job) -> bool {
        self.jobs.as_ref().is_some_and(|j| j.send(job).is_ok())
    }
}

impl Drop for Pipeline {
    fn drop(&mut self) {
        // Closing the job channel ends the lines thread, which closes the stage channel and
        // ends the render thread.
        self.jobs = None;
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

fn lines_thread(jobs: Receiver<Job>, out: Sender<Stage>, recycled: Receiver<StrokeMesh>) {
    let mut model: Option<Arc<Prepared>> = None;
    let mut linework = Linework::new();
    let mut spare: Vec<StrokeMesh> = Vec::new();
    while let Ok(job) = jobs.recv() {
        let stage = match job {
            Job::Load(spec) => match load_model(&spec) {
                Ok(m) => {
                    let bounds = m.prepared.mesh.bounds().unwrap_or(Aabb {
                        min: glam::Vec3::splat(-1.0),
                        max: glam::Vec3::splat(1.0),
                    });
                    let info = ModelInfo {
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
                    linework = Linework::new();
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
        if out.send(stage).is_err() {
            return;
        }
    }
}

/// The lines half of a frame: the camera, then (when lines are on) the strokes for it.
fn frame_lines(
    req: Box<FrameRequest>,
    model: Option<&Prepared>,
    linework: &mut Linework,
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
    let strokes = if req.style.lines.enabled {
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
                .map(|m| {
                    // Copy into a recycled mesh: no allocation once the buffers have grown.
                    let mut out = spare.pop().unwrap_or_default();
                    out.clear();
                    out.vertices.extend_from_slice(&m.vertices);
                    out.indices.extend_from_slice(&m.indices);
                    out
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
                Some(m)
            }
            Ok(Err(e)) => return Stage::FrameFailed(req.seq, format!("lines: {e}")),
            Err(e) => {
                // State after a panic is unknown: start the line buffers afresh.
                *linework = Linework::new();
                return Stage::FrameFailed(req.seq, e);
            }
        }
    } else {
        None
    };
    Stage::Frame(Box::new(LinesDone {
        req,
        camera,
        strokes,
        info,
    }))
}

fn render_thread(
    backend: BackendChoice,
    stages: Receiver<Stage>,
    events: Sender<Event>,
    recycle: Sender<StrokeMesh>,
    wake: impl Fn(),
) {
    let send = |e: Event| {
        let ok = events.send(e).is_ok();
        wake();
        ok
    };
    let mut renderer = match Renderer::new(&GpuOptions {
        backend: Some(backend),
    }) {
        Ok(r) => r,
        Err(e) => {
            send(Event::Fatal(e.to_string()));
            return;
        }
    };
    if !send(Event::Ready(renderer.adapter_summary())) {
        return;
    }
    let mut mesh: Option<GpuMesh> = None;
    while let Ok(stage) = stages.recv() {
        let event = match stage {
            Stage::Model(prepared, caps, mut info) => {
                let t0 = Instant::now();
                match renderer.upload(&prepared.mesh) {
                    Ok(mut m) => {
                        m.set_closed(prepared.report.is_closed());
                        m.set_hole_caps(caps);
                        mesh = Some(m);
                        info.load_time += t0.elapsed();
                        Event::ModelLoaded(info)
                    }
                    Err(e) => {
                        mesh = None;
                        Event::ModelFailed(format!("{}: cannot upload the mesh: {e}", info.spec))
                    }
                }
            }
            Stage::Failed(e) => Event::ModelFailed(e),
            Stage::FrameFailed(seq, e) => Event::Frame(Err((seq, e))),
            Stage::Frame(done) => {
                let LinesDone {
                    req,
                    camera,
                    strokes,
                    mut info,
                } = *done;
                let seq = req.seq;
                let result = match &mesh {
                    None => Err("no model is uploaded".to_owned()),
                    Some(m) => {
                        let t0 = Instant::now();
                        let r = render_frame(&mut renderer, m, &camera, &req, strokes.as_ref());
                        info.render = t0.elapsed();
                        info.readback = renderer.last_timings().readback;
                        info.msaa = renderer.last_sample_count() > 1;
                        info.triangles_sent = renderer.last_drawn_triangles().iter().sum();
                        r
                    }
                };
                if let Some(s) = strokes {
                    let _ = recycle.send(s);
                }
                let done = result.and_then(|image| match &req.purpose {
                    Purpose::View => Ok(Box::new(FrameDone {
                        image: Some(image),
                        saved: None,
                        info,
                    })),
                    Purpose::Screenshot(path) => {
                        write_png_atomic(path, image.width, image.height, &image.rgba8)
                            .map_err(|e| e.to_string())?;
                        Ok(Box::new(FrameDone {
                            image: None,
                            saved: Some(path.clone()),
                            info,
                        }))
                    }
                });
                Event::Frame(done.map_err(|e| (seq, e)))
            }
        };
        if !send(event) {
            return;
        }
    }
}

/// One GPU frame with its strokes (depth-tested against the surface), read back.
fn render_frame(
    renderer: &mut Renderer,
    mesh: &GpuMesh,
    camera: &Camera,
    req: &FrameRequest,
    strokes: Option<&StrokeMesh>,
) -> Result<Image, String> {
    let opts = FrameOptions {
        width: req.width,
        height: req.height,
        background: req.background,
        surface: true,
    };
    catch_panic("render", || {
        renderer.render_lines(
            mesh,
            camera,
            &req.style.shading,
            &opts,
            strokes,
            StrokeDepth::default(),
        )
    })?
    .map_err(|e| e.to_string())
}
