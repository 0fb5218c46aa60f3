//! `inkshade render` with one model: one PNG or SVG image.

use std::time::Instant;

use anyhow::Result;
use inkshade_core::topology::PrepareOptions;

use super::{RenderCmd, check_output};
use crate::gpu::{self, GpuStart};
use crate::model::{DEFAULT_MODEL, load_model};
use crate::output;
use crate::scene::Scene;

/// Runs `inkshade render` on the one model of `cmd` (default: [`DEFAULT_MODEL`]).
pub fn run(cmd: &RenderCmd) -> Result<()> {
    let spec = cmd.models.first().map_or(DEFAULT_MODEL, String::as_str);
    let start = Instant::now();
    let out = cmd.single_output(spec);
    check_output(&out)?;
    let style = cmd.render.style()?;
    let view = cmd.render.view()?;
    let is_svg = out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    super::warn_unused(cmd, &style, is_svg);
    // Only shading uses the mesh's vertex normals (stroke widths sample welded normals the
    // line stage makes itself), so plain vector output skips generating them.
    let shades = !is_svg || cmd.svg.svg_fill != crate::svg_out::SvgFill::None;
    let prepare = {
        let mut o = PrepareOptions::default();
        o.generate_normals = shades;
        o
    };
    let gpu = (!is_svg).then(|| GpuStart::spawn(cmd.render.backend, &style, &view));
    let mut model = load_model(spec, cmd.render.texture.as_deref(), &prepare)?;
    model.print_warnings();
    model.apply_style(&style)?;
    if is_svg {
        let t = Instant::now();
        // Only the raster fill needs a GPU: plain vector output runs on the CPU alone.
        let (model, raster) = if crate::svg_out::needs_gpu(&cmd.svg) {
            let mut renderer = gpu::start(cmd.render.backend)?;
            let (m, png) = crate::svg_out::raster_fill(model, &mut renderer, &style, &view)?;
            (m, Some(png))
        } else {
            (model, None)
        };
        let r = crate::svg_out::write(&out, &model, raster, &style, &view, &cmd.svg)?;
        if !cmd.quiet {
            eprintln!(
                "wrote {} ({}x{}, {} visible pieces, {} hidden, {} band rings) in {:.0} ms \
                 (svg {:.0} ms)",
                out.display(),
                view.size.0,
                view.size.1,
                r.visible_pieces,
                r.hidden_pieces,
                r.band_rings,
                start.elapsed().as_secs_f64() * 1e3,
                t.elapsed().as_secs_f64() * 1e3
            );
            if let Some(p) = r.plotter {
                eprintln!(
                    "plotter: {} paths merged into {}, pen-up travel {:.0} px -> {:.0} px",
                    p.paths_in, p.paths_out, p.travel_before_px, p.travel_after_px
                );
            }
        }
        return Ok(());
    }
    let t_gpu = Instant::now();
    let (mut renderer, init) = match gpu {
        Some(g) => g.join()?,
        None => (gpu::start(cmd.render.backend)?, t_gpu.elapsed()),
    };
    let waited = t_gpu.elapsed();
    let (load_time, topology_time) = (model.load_time, model.topology_time);
    let mut scene = Scene::new(model, &mut renderer)?;
    let inkshade_gpu::Frame { image, report } = scene.frame(&mut renderer, &style, &view)?;
    let t_png = Instant::now();
    output::write_png(&out, image.width, image.height, &image.rgba8)?;
    let png = t_png.elapsed();
    let triangles = scene.model.prepared.mesh.triangle_count();
    if cmd.timings {
        let t = report.timings;
        let l = scene.line_stats();
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        eprintln!("adapter:    {}", gpu::adapter_summary(&renderer));
        eprintln!("load:       {:8.1} ms", ms(load_time));
        eprintln!("topology:   {:8.1} ms", ms(topology_time));
        eprintln!(
            "gpu init:   {:8.1} ms (in parallel with loading; then waited {:.1} ms for it \
             and the warm-up)",
            ms(init),
            ms(waited)
        );
        eprintln!("upload:     {:8.1} ms", ms(scene.upload_time()));
        if style.lines.enabled {
            eprintln!(
                "lines:      {:8.1} ms ({} edges, {} strokes; extract {:.2}, chain {:.2}, \
                 tessellate {:.2})",
                ms(l.extract + l.chain + l.tessellate),
                l.edges,
                l.strokes,
                ms(l.extract),
                ms(l.chain),
                ms(l.tessellate)
            );
        }
        eprintln!(
            "render:     {:8.1} ms ({}{})",
            ms(t.render),
            match report.samples {
                1 => "1 sample per pixel".to_owned(),
                n => format!("{n}x MSAA"),
            },
            match (report.culled, report.hole_redraw.as_slice()) {
                (false, _) => String::new(),
                (true, []) => ", back faces culled".to_owned(),
                (true, rects) => format!(
                    ", back faces culled, and drawn again in {} px where holes face the eye",
                    rects
                        .iter()
                        .map(|r| format!("{}x{}", r[2] - r[0], r[3] - r[1]))
                        .collect::<Vec<_>>()
                        .join(" + ")
                ),
            }
        );
        let [main, again] = report.drawn_triangles;
        eprintln!(
            "triangles:  {main} of {} sent to the GPU{}",
            triangles,
            if again > 0 {
                format!(", and {again} again behind holes")
            } else {
                String::new()
            }
        );
        eprintln!("readback:   {:8.1} ms", ms(t.readback));
        eprintln!("png:        {:8.1} ms", ms(png));
        eprintln!("total:      {:8.1} ms", ms(start.elapsed()));
    }
    if !cmd.quiet {
        if let Some(why) = gpu::msaa_dropped(&renderer, &style) {
            eprintln!("note: {why}");
        }
        eprintln!(
            "wrote {} ({}x{}, {triangles} triangles) in {:.0} ms",
            out.display(),
            image.width,
            image.height,
            start.elapsed().as_secs_f64() * 1e3
        );
    }
    Ok(())
}
