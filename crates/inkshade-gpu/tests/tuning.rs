//! The two raster tunings give the same images: the golden scenes, set up as the CLI sets them
//! up (closed meshes declared closed, open ones with their hole patches), rendered with and
//! without MSAA under [`RasterTuning::software`] (CPU culling, coverage culling, the redraw
//! behind holes) and [`RasterTuning::hardware`] (the index buffer as it is, GPU culling of
//! closed meshes only) must match byte for byte.

mod common;

use common::scenes::{cases, load};
use inkshade_core::camera::Camera;
use inkshade_core::illum::AaMode;
use inkshade_core::linework::Linework;
use inkshade_core::topology::HoleCaps;
use inkshade_gpu::{FrameOptions, RasterTuning, StrokeDepth};

const SIZE: u32 = 256;

#[test]
fn both_tunings_render_the_golden_scenes_alike() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let (mut compared, mut culled, mut redrawn, mut left_out) = (0, 0, 0, 0);
    for case in cases() {
        let Some(prepared) = load(&case.model) else {
            continue;
        };
        let mut gpu = r.upload(&prepared.mesh).expect("upload");
        gpu.set_closed(prepared.report.is_closed());
        gpu.set_hole_caps(HoleCaps::build(&prepared).ok());
        let bounds = gpu.bounds().unwrap_or(common::unit_bounds());
        let camera = Camera::frame(bounds, &case.camera, SIZE, SIZE);
        let opts = {
            let mut o = FrameOptions::default();
            o.width = SIZE;
            o.height = SIZE;
            o
        };
        for aa in [case.style.aa, AaMode::None] {
            let style = {
                let mut o = case.style.clone();
                o.aa = aa;
                o
            };
            let mut linework = Linework::new();
            let strokes = case.lines.as_ref().map(|l| {
                linework
                    .frame(&prepared.mesh, &prepared.topology, &camera, &style, l)
                    .expect("lines")
            });
            let mut shot = |tuning: RasterTuning| {
                r.set_raster_tuning(tuning);
                r.render_lines(
                    &gpu,
                    &camera,
                    &style,
                    &opts,
                    strokes,
                    StrokeDepth::default(),
                )
            };
            let (soft, hard) = match (
                shot(RasterTuning::software()),
                shot(RasterTuning::hardware()),
            ) {
                (Ok(s), Ok(h)) => (s, h),
                (Err(e), _) | (_, Err(e)) if strokes.is_some() => {
                    eprintln!(
                        "SKIP: {}: this adapter cannot draw strokes ({e})",
                        case.name
                    );
                    continue;
                }
                (Err(e), _) | (_, Err(e)) => panic!("{}: {e}", case.name),
            };
            let what = format!(
                "{} {aa:?} (software: culled {}, redraw {:?}, sent {:?}; hardware: culled {}, \
                 sent {:?})",
                case.name,
                soft.report.culled,
                soft.report.hole_redraw,
                soft.report.drawn_triangles,
                hard.report.culled,
                hard.report.drawn_triangles,
            );
            let differ = soft
                .image
                .rgba8
                .chunks_exact(4)
                .zip(hard.image.rgba8.chunks_exact(4))
                .enumerate()
                .filter(|(_, (a, b))| a != b)
                .map(|(i, (a, b))| (i as u32 % SIZE, i as u32 / SIZE, a.to_vec(), b.to_vec()))
                .collect::<Vec<_>>();
            assert!(
                differ.is_empty(),
                "{what}: {} pixels differ, first {:?}",
                differ.len(),
                differ.first()
            );
            // The hardware tuning sends the whole index buffer.
            assert_eq!(
                hard.report.drawn_triangles,
                [gpu.triangle_count(), 0],
                "{what}"
            );
            assert!(hard.report.hole_redraw.is_empty(), "{what}");
            compared += 1;
            culled += usize::from(soft.report.culled);
            redrawn += usize::from(!soft.report.hole_redraw.is_empty());
            left_out += usize::from(soft.report.drawn_triangles[0] < gpu.triangle_count());
        }
    }
    eprintln!(
        "{compared} frames identical under both tunings; the software tuning culled {culled}, \
         redrew behind holes in {redrawn}, and left triangles out in {left_out}"
    );
    // The comparison covers the software path's savings, not only frames where it sends all.
    assert!(
        compared == 0 || (culled > 0 && left_out > 0),
        "nothing was culled"
    );
    r.set_raster_tuning(RasterTuning::software());
}
