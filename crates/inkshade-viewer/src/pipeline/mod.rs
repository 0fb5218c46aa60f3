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
//! The files follow the roles: the messages between the UI and the pipeline (`messages.rs`),
//! the lines thread (`lines.rs`), what it hands the render workers (`stage.rs`) and how it
//! picks one for each frame (`route.rs`), the render workers (`workers.rs`), which draw each
//! frame (`draw.rs`) and, two of them, keep apart (`pace.rs`).
//!
//! Every `Job::Frame` produces exactly one `Event::Frame` (success or failure) so the UI can
//! count frames in flight.

mod draw;
mod lines;
mod messages;
mod pace;
mod route;
mod stage;
mod workers;

use std::sync::Arc;
use std::sync::mpsc::{self, Receiver, Sender};
use std::thread::JoinHandle;

use inkshade_core::stroke::StrokeMesh;
use inkshade_gpu::BackendChoice;

pub(crate) use messages::{Event, FrameRequest, Job, ModelInfo, Purpose};

use lines::lines_thread;
use stage::Worker;
use workers::{Outbox, render_thread};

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
    /// software rasterizer and 1 on a GPU (see `workers.rs`).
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
