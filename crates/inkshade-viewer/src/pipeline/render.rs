//! The viewer's worker threads, so the stages of consecutive frames overlap:
//!
//! ```text
//! UI thread ──Job──▶ lines thread ──Stage──▶ render worker 0 ──Event──▶ UI thread
//!   (egui,            (load + prepare;   └──▶ render worker 1 ──Event──┘
//!    present)          Linework per frame)    (each: Renderer with its own device:
//!                                              upload, GPU frame, read-back)
//! ```
//!
//! While a render worker draws frame `k`, the lines thread already extracts the silhouettes of
//! frame `k + 1` from its camera and the UI thread presents frame `k - 1`. Messages flow in one
//! direction, in order, so a frame requested after a model load always sees the new model:
//! every worker gets every model before the frames that follow it.
//!
//! **Two render workers on a software rasterizer.** Lavapipe and llvmpipe run a frame in
//! phases: vertex shading and triangle binning on the queue's one thread, then rasterizing on
//! every core, then the read-back. With one device the cores wait out the single-threaded
//! phases (about 8 ms of the bunny's frame, and the scheduler sometimes leaves both
//! rasterizer threads on one core). With two devices, each with its own queue thread and
//! rasterizer threads, frames alternate between them and one frame's rasterizing overlaps the
//! next frame's vertex work; on the 2-core test machine that took the bunny from 24-26 to
//! 29-30 fps and Armadillo from about 12 to 15. A GPU gets one worker (its own hardware already
//! overlaps, and a second copy of a big mesh would cost video memory). Frames can then finish
//! out of order; the UI shows only frames newer than the one on screen.
//!
//! **Pacing.** Left alone, the two workers drifted into step: both started a frame within a
//! few milliseconds, shared the cores, and finished in either order, and the UI dropped 10-15%
//! of the bunny's frames as late. A worker therefore waits, before it starts a frame, until the
//! other worker's older frame has had half a mean frame time to itself ([`Pace`]); the two stay
//! half a frame apart and finish in order.
//!
//! Every `Job::Frame` produces exactly one `Event::Frame` (success or failure) so the UI can
//! count frames in flight.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Condvar, Mutex};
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
    /// Load and prepare a model (path or built-in) with these loader limits, replacing the
    /// current one on success.
    Load(String, Box<inkshade_core::io::LoadOptions>),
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
    /// The request's [`FrameRequest::seq`]: with two render workers frames can finish out of
    /// order.
    pub seq: u64,
}

/// What the pipeline reports to the UI.
pub(crate) enum Event {
    /// The renderer is up, on this adapter, with this many render workers (1 or 2).
    Ready {
        /// [`Renderer::adapter_summary`].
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

/// From the lines thread to a render worker.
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

/// A render worker as the lines thread sees it.
struct Worker {
    stages: Sender<Stage>,
    /// False once a second worker has retired (it could not upload a model); frames then go to
    /// the others. The first worker never retires.
    alive: Arc<AtomicBool>,
}

/// The running pipeline; dropping it stops its threads.
pub(crate) struct Pipeline {
    jobs: Option<Sender<Job>>,
    /// Events for the UI, in order.
    pub events: Receiver<Event>,
    threads: Vec<JoinHandle<()>>,
}

impl Pipeline {
    /// Starts the lines and render threads; `wake` is called after every event so the UI can
    /// redraw. `workers` is the number of render workers (1 or 2); `None` picks 2 on a
    /// software rasterizer and 1 on a GPU (see the [module documentation](self)).
    pub fn start(
        backend: BackendChoice,
        workers: Option<u32>,
        wake: impl Fn() + Send + Sync + 'static,
    ) -> Pipeline {
        let (job_tx, job_rx) = mpsc::channel::<Job>();
        let (workers_tx, workers_rx) = mpsc::channel::<Vec<Worker>>();
        let (event_tx, event_rx) = mpsc::channel::<Event>();
        let (recycle_tx, recycle_rx) = mpsc::channel::<StrokeMesh>();
        let lines = std::thread::Builder::new()
            .name("inkshade-lines".into())
            .spawn(move || lines_thread(job_rx, workers_rx, recycle_rx));
        let out = Outbox {
            events: event_tx,
            recycle: recycle_tx,
            wake: Arc::new(wake),
        };
        let render = std::thread::Builder::new()
            .name("inkshade-render".into())
            .spawn(move || render_thread(backend, workers, workers_tx, out));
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
        // Closing the job channel ends the lines thread, which closes the stage channels and
        // ends the render workers.
        self.jobs = None;
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

fn lines_thread(
    jobs: Receiver<Job>,
    workers: Receiver<Vec<Worker>>,
    recycled: Receiver<StrokeMesh>,
) {
    // The workers arrive once the renderer is up; a model loads meanwhile.
    let mut workers = Lazy::Waiting(workers);
    let mut turn = 0;
    let mut model: Option<Arc<Prepared>> = None;
    let mut linework = Linework::new();
    let mut spare: Vec<StrokeMesh> = Vec::new();
    while let Ok(job) = jobs.recv() {
        let stage = match job {
            Job::Load(spec, options) => match load_model(&spec, &options) {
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

/// Sends a stage on: a model to every worker, a frame to the next live worker in turn, a
/// failure to the first worker (which reports it). Returns false when the first worker is gone.
fn route(workers: &[Worker], stage: Stage, turn: &mut usize) -> bool {
    match stage {
        Stage::Model(prepared, caps, info) => {
            for w in &workers[1..] {
                if w.alive.load(Ordering::Acquire) {
                    let _ =
                        w.stages
                            .send(Stage::Model(prepared.clone(), caps.clone(), info.clone()));
                }
            }
            workers[0]
                .stages
                .send(Stage::Model(prepared, caps, info))
                .is_ok()
        }
        Stage::Frame(done) => {
            let mut frame = Stage::Frame(done);
            for _ in 0..workers.len() {
                *turn = (*turn + 1) % workers.len();
                let w = &workers[*turn];
                if *turn != 0 && !w.alive.load(Ordering::Acquire) {
                    continue;
                }
                match w.stages.send(frame) {
                    Ok(()) => return true,
                    // A retired worker's channel: try the next one.
                    Err(mpsc::SendError(back)) => frame = back,
                }
            }
            workers[0].stages.send(frame).is_ok()
        }
        other => workers[0].stages.send(other).is_ok(),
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

/// Where a render worker's results go.
#[derive(Clone)]
struct Outbox {
    events: Sender<Event>,
    /// Stroke meshes back to the lines thread for reuse.
    recycle: Sender<StrokeMesh>,
    /// Wakes the UI.
    wake: Arc<dyn Fn() + Send + Sync>,
}

impl Outbox {
    /// Sends an event and wakes the UI; false when the UI is gone.
    fn send(&self, e: Event) -> bool {
        let ok = self.events.send(e).is_ok();
        (self.wake)();
        ok
    }
}

/// Keeps two render workers half a frame apart (see the [module documentation](self)).
#[derive(Default)]
struct Pace {
    state: Mutex<PaceState>,
    /// Signalled when a worker finishes a frame.
    finished: Condvar,
}

#[derive(Default)]
struct PaceState {
    /// Per worker: the frame it draws and when it started.
    busy: [Option<(u64, Instant)>; 2],
    /// A running mean of the time a frame takes, `None` until one was drawn.
    mean: Option<Duration>,
}

/// How long a worker must still wait before it starts frame `seq`, while the other worker
/// draws `other` (its frame and start time): until an older frame has had half a mean frame
/// time (`mean`) to itself. Zero when the other is idle, draws a newer frame, or no frame
/// time is known yet.
fn head_start_left(
    other: Option<(u64, Instant)>,
    seq: u64,
    mean: Option<Duration>,
    now: Instant,
) -> Duration {
    match (other, mean) {
        (Some((older, started)), Some(mean)) if older < seq => {
            (started + mean / 2).saturating_duration_since(now)
        }
        _ => Duration::ZERO,
    }
}

impl Pace {
    fn lock(&self) -> std::sync::MutexGuard<'_, PaceState> {
        // The state is plain data, valid whatever a panicking holder left.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Waits until worker `me` (0 or 1) may start frame `seq`, and records that it has.
    fn start(&self, me: usize, seq: u64) {
        let mut st = self.lock();
        loop {
            let left = head_start_left(st.busy[1 - me], seq, st.mean, Instant::now());
            if left.is_zero() {
                break;
            }
            st = match self.finished.wait_timeout(st, left) {
                Ok((g, _)) => g,
                Err(e) => e.into_inner().0,
            };
        }
        st.busy[me] = Some((seq, Instant::now()));
    }

    /// Records that worker `me` finished its frame, which took `took`.
    fn finish(&self, me: usize, took: Duration) {
        let mut st = self.lock();
        st.busy[me] = None;
        st.mean = Some(st.mean.map_or(took, |m| m.mul_f64(0.8) + took.mul_f64(0.2)));
        drop(st);
        self.finished.notify_all();
    }
}

/// A worker's part in the pipeline.
enum Role {
    /// Reports models and failures; never retires.
    First,
    /// Works silently; retires (sending its frames to the first worker) if it cannot upload a
    /// model.
    Second {
        alive: Arc<AtomicBool>,
        first: Sender<Stage>,
    },
}

/// Makes the renderer (and on a software rasterizer a second one, see the [module
/// documentation](self)), hands the workers to the lines thread and serves as the first worker.
fn render_thread(
    backend: BackendChoice,
    workers: Option<u32>,
    register: Sender<Vec<Worker>>,
    out: Outbox,
) {
    let options = GpuOptions {
        backend: Some(backend),
    };
    let renderer = match Renderer::new(&options) {
        Ok(r) => r,
        Err(e) => {
            // Dropping `register` tells the lines thread that nothing will be drawn.
            out.send(Event::Fatal(e.to_string()));
            return;
        }
    };
    let adapter = renderer.adapter_summary();
    let want = workers.unwrap_or(if renderer.is_software() { 2 } else { 1 });
    let (first_tx, first_rx) = mpsc::channel::<Stage>();
    let mut list = vec![Worker {
        stages: first_tx.clone(),
        alive: Arc::new(AtomicBool::new(true)),
    }];
    let mut second = None;
    let mut notice = None;
    let pace = Arc::new(Pace::default());
    if want >= 2 {
        match Renderer::new(&options) {
            Ok(r) => {
                let (tx, rx) = mpsc::channel::<Stage>();
                let alive = Arc::new(AtomicBool::new(true));
                let role = Role::Second {
                    alive: alive.clone(),
                    first: first_tx.clone(),
                };
                let o = out.clone();
                let p = pace.clone();
                match std::thread::Builder::new()
                    .name("inkshade-render2".into())
                    .spawn(move || serve(r, rx, &o, role, Some((&p, 1))))
                {
                    Ok(handle) => {
                        list.push(Worker { stages: tx, alive });
                        second = Some(handle);
                    }
                    Err(e) => {
                        notice = Some(format!("one render worker (cannot start a second: {e})"))
                    }
                }
            }
            Err(e) => notice = Some(format!("one render worker (a second device failed: {e})")),
        }
    }
    // Only the workers hold the first worker's sender now: its channel closes when the lines
    // thread and the second worker are done.
    drop(first_tx);
    let count = list.len() as u32;
    if register.send(list).is_err() {
        return;
    }
    if !out.send(Event::Ready {
        adapter,
        workers: count,
    }) {
        return;
    }
    if let Some(n) = notice {
        out.send(Event::Notice(n));
    }
    let paced = second.is_some().then_some((&*pace, 0));
    serve(renderer, first_rx, &out, Role::First, paced);
    if let Some(h) = second {
        let _ = h.join();
    }
}

/// A render worker's loop: uploads models and draws frames until the stage channel closes.
/// `pace`: the pacing shared with the other worker, and this worker's index in it.
fn serve(
    renderer: Renderer,
    stages: Receiver<Stage>,
    out: &Outbox,
    role: Role,
    pace: Option<(&Pace, usize)>,
) {
    let mut renderer = Some(renderer);
    let mut mesh: Option<GpuMesh> = None;
    while let Ok(stage) = stages.recv() {
        let Some(r) = renderer.as_mut() else {
            // Retired: hand frames to the first worker; models no longer matter here.
            if let (Role::Second { first, .. }, Stage::Frame(_) | Stage::FrameFailed(..)) =
                (&role, &stage)
                && first.send(stage).is_err()
            {
                return;
            }
            continue;
        };
        let event = match stage {
            Stage::Model(prepared, caps, mut info) => {
                let t0 = Instant::now();
                // The old mesh first: two copies of a big mesh may not fit.
                mesh = None;
                match r.upload(&prepared.mesh) {
                    Ok(mut m) => {
                        m.set_closed(prepared.report.is_closed());
                        m.set_hole_caps(caps);
                        mesh = Some(m);
                        info.load_time += t0.elapsed();
                        match role {
                            Role::First => Event::ModelLoaded(info),
                            Role::Second { .. } => continue,
                        }
                    }
                    Err(e) => match &role {
                        Role::First => Event::ModelFailed(format!(
                            "{}: cannot upload the mesh: {e}",
                            info.spec
                        )),
                        Role::Second { alive, .. } => {
                            alive.store(false, Ordering::Release);
                            renderer = None;
                            Event::Notice(format!(
                                "{}: the second render worker cannot upload the mesh ({e}); \
                                 frames continue on one device",
                                info.spec
                            ))
                        }
                    },
                }
            }
            Stage::Failed(e) => Event::ModelFailed(e),
            Stage::FrameFailed(seq, e) => Event::Frame(Err((seq, e))),
            Stage::Frame(done) => {
                let seq = done.req.seq;
                if let Some((p, me)) = pace {
                    p.start(me, seq);
                }
                let t0 = Instant::now();
                let result = draw(r, mesh.as_ref(), *done, &out.recycle);
                if let Some((p, me)) = pace {
                    p.finish(me, t0.elapsed());
                }
                Event::Frame(result)
            }
        };
        if !out.send(event) {
            return;
        }
    }
}

/// Draws a frame whose lines are done, and saves it for a screenshot.
fn draw(
    renderer: &mut Renderer,
    mesh: Option<&GpuMesh>,
    done: LinesDone,
    recycle: &Sender<StrokeMesh>,
) -> Result<Box<FrameDone>, (u64, String)> {
    let LinesDone {
        req,
        camera,
        strokes,
        mut info,
    } = done;
    let seq = req.seq;
    let result = match mesh {
        None => Err("no model is uploaded".to_owned()),
        Some(m) => {
            let t0 = Instant::now();
            let r = render_frame(renderer, m, &camera, &req, strokes.as_ref());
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
            seq,
        })),
        Purpose::Screenshot(path) => {
            write_png_atomic(path, image.width, image.height, &image.rgba8)
                .map_err(|e| e.to_string())?;
            Ok(Box::new(FrameDone {
                image: None,
                saved: Some(path.clone()),
                info,
                seq,
            }))
        }
    });
    done.map_err(|e| (seq, e))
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

#[cfg(test)]
mod tests {
    use super::*;
    use inkshade_core::camera::CameraParams;
    use inkshade_core::procedural::cube;
    use inkshade_core::topology::{PrepareOptions, prepare};

    fn frame(seq: u64) -> Stage {
        let req = FrameRequest {
            seq,
            orbit: Orbit::new(CameraParams::default()),
            width: 64,
            height: 64,
            style: Style::default(),
            background: [1.0; 4],
            purpose: Purpose::View,
        };
        let bounds = Aabb {
            min: glam::Vec3::splat(-1.0),
            max: glam::Vec3::splat(1.0),
        };
        let camera = req.orbit.camera(bounds, 64, 64);
        Stage::Frame(Box::new(LinesDone {
            req: Box::new(req),
            camera,
            strokes: None,
            info: FrameInfo::default(),
        }))
    }

    fn model() -> Stage {
        let prepared = prepare(cube(), &PrepareOptions::default()).expect("a cube prepares");
        let info = ModelInfo {
            spec: "cube".into(),
            triangles: 12,
            vertices: 8,
            bounds: Aabb {
                min: glam::Vec3::ZERO,
                max: glam::Vec3::ZERO,
            },
            warnings: Vec::new(),
            load_time: Duration::ZERO,
        };
        Stage::Model(Arc::new(prepared), None, info)
    }

    fn workers(n: usize) -> (Vec<Worker>, Vec<Receiver<Stage>>) {
        (0..n)
            .map(|_| {
                let (tx, rx) = mpsc::channel();
                let w = Worker {
                    stages: tx,
                    alive: Arc::new(AtomicBool::new(true)),
                };
                (w, rx)
            })
            .unzip()
    }

    /// What each receiver got: `M` for a model, the seq for a frame, `F` for a failure.
    fn received(rxs: &[Receiver<Stage>]) -> Vec<String> {
        rxs.iter()
            .map(|rx| {
                rx.try_iter()
                    .map(|s| match s {
                        Stage::Model(..) => "M".to_owned(),
                        Stage::Frame(d) => d.req.seq.to_string(),
                        Stage::Failed(_) | Stage::FrameFailed(..) => "F".to_owned(),
                    })
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .collect()
    }

    #[test]
    fn frames_alternate_and_every_worker_gets_each_model_first() {
        let (ws, rxs) = workers(2);
        let mut turn = 0;
        for stage in [model(), frame(1), frame(2), frame(3), model(), frame(4)] {
            assert!(route(&ws, stage, &mut turn));
        }
        assert!(route(&ws, Stage::FrameFailed(5, "x".into()), &mut turn));
        assert!(route(&ws, Stage::Failed("y".into()), &mut turn));
        assert_eq!(received(&rxs), ["M 2 M 4 F F", "M 1 3 M"]);
    }

    #[test]
    fn a_retired_worker_gets_nothing_more() {
        let (ws, rxs) = workers(2);
        let mut turn = 0;
        assert!(route(&ws, frame(1), &mut turn));
        ws[1].alive.store(false, Ordering::Release);
        for stage in [model(), frame(2), frame(3)] {
            assert!(route(&ws, stage, &mut turn));
        }
        assert_eq!(received(&rxs), ["M 2 3", "1"]);
    }

    #[test]
    fn a_closed_channel_passes_the_frame_on() {
        let (ws, mut rxs) = workers(2);
        drop(rxs.pop());
        let mut turn = 0;
        assert!(route(&ws, frame(1), &mut turn));
        assert!(route(&ws, frame(2), &mut turn));
        assert_eq!(received(&rxs), ["1 2"]);
    }

    #[test]
    fn an_older_frame_gets_half_a_frame_time_to_itself() {
        let t0 = Instant::now();
        let ms = Duration::from_millis;
        let mean = Some(ms(40));
        // The other worker started frame 7 at t0: frame 8 waits until t0 + 20 ms.
        assert_eq!(head_start_left(Some((7, t0)), 8, mean, t0), ms(20));
        assert_eq!(head_start_left(Some((7, t0)), 8, mean, t0 + ms(15)), ms(5));
        assert_eq!(head_start_left(Some((7, t0)), 8, mean, t0 + ms(30)), ms(0));
        // No wait behind a newer frame, an idle worker, or before any frame time is known.
        assert_eq!(head_start_left(Some((9, t0)), 8, mean, t0), ms(0));
        assert_eq!(head_start_left(None, 8, mean, t0), ms(0));
        assert_eq!(head_start_left(Some((7, t0)), 8, None, t0), ms(0));
    }

    #[test]
    fn a_paced_worker_starts_when_the_other_finishes() {
        let pace = Arc::new(Pace::default());
        // A mean frame time of 10 s: only the other worker's finish can end the wait soon.
        pace.start(0, 1);
        pace.finish(0, Duration::from_secs(10));
        pace.start(0, 2);
        let p = pace.clone();
        let waiter = std::thread::spawn(move || {
            let t = Instant::now();
            p.start(1, 3);
            t.elapsed()
        });
        std::thread::sleep(Duration::from_millis(50));
        pace.finish(0, Duration::from_secs(10));
        let waited = waiter.join().expect("the waiter finishes");
        assert!(
            waited >= Duration::from_millis(40) && waited < Duration::from_secs(4),
            "waited {waited:?}"
        );
        assert_eq!(pace.lock().busy[1].map(|b| b.0), Some(3));
    }

    #[test]
    fn one_worker_takes_every_frame() {
        let (ws, rxs) = workers(1);
        let mut turn = 0;
        for stage in [frame(1), model(), frame(2)] {
            assert!(route(&ws, stage, &mut turn));
        }
        assert_eq!(received(&rxs), ["1 M 2"]);
        drop(rxs);
        assert!(!route(&ws, frame(3), &mut turn), "the first worker is gone");
    }
}
