//! Frame scheduling: which render worker gets each stage from the lines thread.

use std::sync::atomic::Ordering;
use std::sync::mpsc;

use super::stage::{Stage, Worker};

/// Sends a stage on: a model to every worker, a frame to the next live worker in turn, a
/// failure to the first worker (which reports it). Returns false when the first worker is gone.
pub(super) fn route(workers: &[Worker], stage: Stage, turn: &mut usize) -> bool {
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

#[cfg(test)]
mod tests {
    use std::sync::Arc;
    use std::sync::atomic::AtomicBool;
    use std::sync::mpsc::Receiver;
    use std::time::Duration;

    use inkshade_core::camera::CameraParams;
    use inkshade_core::mesh::Aabb;
    use inkshade_core::procedural::cube;
    use inkshade_core::style::Style;
    use inkshade_core::topology::{PrepareOptions, prepare};

    use super::*;
    use crate::orbit::Orbit;
    use crate::pipeline::messages::{FrameRequest, ModelInfo, Purpose};
    use crate::pipeline::stage::LinesDone;
    use crate::stats::FrameInfo;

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
            strokes: Vec::new(),
            warnings: Vec::new(),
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
            auto_up: inkshade_core::up_axis::UpDecision {
                axis: inkshade_core::camera::UpAxis::Y,
                reason: String::new(),
            },
            frame_points: Arc::new(Vec::new()),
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
