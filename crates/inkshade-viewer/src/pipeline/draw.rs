//! One frame on a render worker: the GPU frame with its strokes, read back, and saved for a
//! screenshot.

use std::sync::mpsc::Sender;
use std::time::Instant;

use inkshade_core::camera::Camera;
use inkshade_core::stroke::StrokeMesh;
use inkshade_gpu::{Frame, FrameOptions, GpuMesh, Renderer, StrokeDepth};

use super::messages::{FrameDone, FrameRequest, Purpose};
use super::stage::LinesDone;
use crate::model::catch_panic;
use crate::snapshot::write_png_atomic;

/// Draws a frame whose lines are done, and saves it for a screenshot.
pub(super) fn draw(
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
        ..
    } = done;
    let seq = req.seq;
    let result = match mesh {
        None => Err("no model is uploaded".to_owned()),
        Some(m) => {
            let t0 = Instant::now();
            let sets: Vec<(&StrokeMesh, StrokeDepth)> =
                strokes.iter().map(|(m, d)| (m, *d)).collect();
            let r = render_frame(renderer, m, &camera, &req, &sets);
            info.render = t0.elapsed();
            r.map(|frame| {
                info.readback = frame.report.timings.readback;
                info.msaa = frame.report.samples > 1;
                info.triangles_sent = frame.report.drawn_triangles.iter().sum();
                frame.image
            })
        }
    };
    for (s, _) in strokes {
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

/// One GPU frame with the strokes of its line sets (each with its depth test), read back.
fn render_frame(
    renderer: &mut Renderer,
    mesh: &GpuMesh,
    camera: &Camera,
    req: &FrameRequest,
    sets: &[(&StrokeMesh, StrokeDepth)],
) -> Result<Frame, String> {
    let opts = {
        let mut o = FrameOptions::default();
        o.width = req.width;
        o.height = req.height;
        o.background = req.background;
        o.surface = true;
        o
    };
    catch_panic("render", || {
        renderer.render_line_sets(mesh, camera, &req.style.shading, &opts, sets)
    })?
    .map_err(|e| e.to_string())
}
