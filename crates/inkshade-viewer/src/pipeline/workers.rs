//! The render workers: each owns a [`Renderer`] with its own device, uploads every model and
//! draws the frames routed to it, reporting to the UI.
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

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::time::Instant;

use inkshade_core::stroke::StrokeMesh;
use inkshade_gpu::{BackendChoice, GpuMesh, GpuOptions, Renderer};

use super::draw::draw;
use super::messages::Event;
use super::pace::Pace;
use super::stage::{Stage, Worker};

/// Where a render worker's results go.
#[derive(Clone)]
pub(super) struct Outbox {
    /// Events for the UI.
    pub events: Sender<Event>,
    /// Stroke meshes back to the lines thread for reuse.
    pub recycle: Sender<StrokeMesh>,
    /// Wakes the UI.
    pub wake: Arc<dyn Fn() + Send + Sync>,
}

impl Outbox {
    /// Sends an event and wakes the UI; false when the UI is gone.
    fn send(&self, e: Event) -> bool {
        let ok = self.events.send(e).is_ok();
        (self.wake)();
        ok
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
pub(super) fn render_thread(
    backend: BackendChoice,
    workers: Option<u32>,
    register: Sender<Vec<Worker>>,
    out: Outbox,
) {
    let options = {
        let mut o = GpuOptions::default();
        o.backend = Some(backend);
        o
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
    let want = workers.unwrap_or(renderer.raster_tuning().render_workers);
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
            Stage::Frame(mut done) => {
                let seq = done.req.seq;
                for w in std::mem::take(&mut done.warnings) {
                    if !out.send(Event::Notice(format!("warning: {w}"))) {
                        return;
                    }
                }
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
