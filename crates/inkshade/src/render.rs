//! `inkshade render`: one model to one image.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Result, bail};
use clap::Args;
use inkshade_core::style::Style;
use inkshade_core::topology::PrepareOptions;
use inkshade_gpu::{BackendChoice, GpuOptions, Renderer, WarmUp};

use crate::model::{Model, load_model};
use crate::output;
use crate::render_args::{BackendArg, RenderArgs};
use crate::scene::{Scene, View};

/// The model `render` uses when none is given.
pub const DEFAULT_MODEL: &str = "knot";

/// Arguments of `inkshade render`.
#[derive(Args, Debug)]
pub struct RenderCmd {
    /// Model files (.obj, .ply, .stl, .gltf, .glb), globs (`models/*.ply`), or built-ins:
    /// sphere, torus, cube, cube-unwelded, knot, blob (`NAME:N` sets the resolution).
    /// Default: knot. Several models render in a batch into the folder given by `-o DIR/`.
    #[arg(value_name = "MODEL")]
    pub models: Vec<String>,
    /// Output image; the format follows the extension: .png (raster) or .svg (vector, with
    /// exact hidden-line removal). For a batch, a folder (ending in `/`) that receives one
    /// `NAME.png` per model.
    #[arg(
        short,
        long,
        value_name = "OUT.png|DIR/",
        default_value = "inkshade.png"
    )]
    pub output: PathBuf,
    /// Print per-stage timings.
    #[arg(long)]
    pub timings: bool,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
    #[command(flatten)]
    pub render: RenderArgs,
    #[command(flatten)]
    pub svg: crate::svg_out::SvgArgs,
}

/// The wgpu options for `--backend`.
pub fn gpu_options(backend: BackendArg) -> GpuOptions {
    GpuOptions {
        backend: Some(match backend {
            BackendArg::Auto => BackendChoice::Auto,
            BackendArg::Vulkan => BackendChoice::Vulkan,
            BackendArg::Gl => BackendChoice::Gl,
        }),
    }
}

/// Checks that `path` has an extension this command can write.
pub fn check_output(path: &Path) -> Result<()> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("png" | "svg") => Ok(()),
        Some(other) => bail!(
            "{}: cannot write .{other} files; use .png (raster) or .svg (vector)",
            path.display()
        ),
        None => bail!(
            "{}: the output needs an extension that names the format (.png or .svg)",
            path.display()
        ),
    }
}

/// Applies `--texture` to every material of the model.
pub fn apply_texture(model: &mut Model, texture: Option<&Path>) -> Result<()> {
    let Some(path) = texture else { return Ok(()) };
    let tex = inkshade_core::io::image::load_texture_file(path)
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let mesh = &mut model.prepared.mesh;
    if mesh.uvs.is_none() {
        eprintln!(
            "warning: {}: the model has no texture coordinates, so --texture has no effect",
            model.spec
        );
    }
    for m in &mut mesh.materials {
        m.texture = Some(tex.clone());
    }
    Ok(())
}

/// Runs `inkshade render`: one model, or a batch.
pub fn run(cmd: &RenderCmd) -> Result<()> {
    let out = cmd.output.to_string_lossy();
    let is_dir =
        out.ends_with('/') || out.ends_with(std::path::MAIN_SEPARATOR) || cmd.output.is_dir();
    if cmd.models.len() > 1 || is_dir || cmd.models.iter().any(|m| is_glob(m)) {
        return crate::batch::run(cmd);
    }
    run_one(
        cmd,
        cmd.models.first().map_or(DEFAULT_MODEL, String::as_str),
    )
}

/// A renderer being started on its own thread, so that adapter and device creation and the
/// shader compilation of the first frame overlap with loading the model.
///
/// Dropping it waits for the thread: a command that fails while the device is still being
/// created (a broken model, a bad texture) must not exit while the driver is mid-start, which
/// crashes Mesa's exit handlers (a segfault after the error message).
pub struct GpuStart {
    handle: Option<std::thread::JoinHandle<Result<(Renderer, std::time::Duration)>>>,
}

impl Drop for GpuStart {
    fn drop(&mut self) {
        if let Some(h) = self.handle.take() {
            // The renderer (or its error) is not wanted: only its thread's end is.
            let _ = h.join();
        }
    }
}

impl GpuStart {
    /// Starts the renderer for `backend` and warms it up for frames of `style` and `view` (an
    /// untextured mesh that is not declared closed: the commonest case; other meshes compile
    /// their pipeline at the first frame as before).
    pub fn spawn(backend: BackendArg, style: &Style, view: &View) -> Self {
        let params = style.shading.clone();
        let kind = WarmUp {
            ortho: view.camera.ortho,
            strokes: style.lines.enabled,
            surface: view.surface,
            ..WarmUp::default()
        };
        let handle = std::thread::spawn(move || {
            let t = Instant::now();
            let mut renderer = Renderer::new(&gpu_options(backend))?;
            let init = t.elapsed();
            // Only a speed-up: a failure here shows again, with its context, at the real frame.
            let _ = renderer.warm_up(&params, &kind);
            Ok((renderer, init))
        });
        GpuStart {
            handle: Some(handle),
        }
    }

    /// Waits for the renderer; also returns how long instance, adapter and device took.
    ///
    /// # Errors
    /// When no adapter opens a device (the message says what to install).
    pub fn join(mut self) -> Result<(Renderer, std::time::Duration)> {
        match self.handle.take().map(std::thread::JoinHandle::join) {
            Some(Ok(r)) => r,
            _ => {
                bail!("the renderer thread stopped unexpectedly; run again with --backend gl")
            }
        }
    }
}

/// Why frames of `style` get no MSAA on `renderer` although the style asks for it, or `None`
/// when they get what they ask for.
pub fn msaa_dropped(renderer: &Renderer, style: &Style) -> Option<String> {
    let aa = style.shading.aa;
    let lines = style.lines.enabled;
    if !aa.msaa() || renderer.sample_count_for(aa, lines) > 1 {
        return None;
    }
    Some(if renderer.is_gl() && lines {
        "the GL backend draws frames with lines without MSAA (a driver limit, see the README); \
         use --backend vulkan for 4x MSAA"
            .to_owned()
    } else {
        "this adapter has no 4x MSAA for the colour format; frames are drawn single-sampled"
            .to_owned()
    })
}

/// Whether a MODEL argument is a glob pattern rather than a path.
pub fn is_glob(s: &str) -> bool {
    s.contains(['*', '?', '[']) && !Path::new(s).exists()
}

fn run_one(cmd: &RenderCmd, spec: &str) -> Result<()> {
    let start = Instant::now();
    check_output(&cmd.output)?;
    let style = cmd.render.style()?;
    let view = cmd.render.view()?;
    let is_svg = cmd
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    // Only shading uses the mesh's vertex normals (stroke widths sample welded normals the
    // line stage makes itself), so plain vector output skips generating them.
    let shades = !is_svg || cmd.svg.svg_fill != crate::svg_out::SvgFill::None;
    let prepare = PrepareOptions {
        generate_normals: shades,
        ..PrepareOptions::default()
    };
    let gpu = (!is_svg).then(|| GpuStart::spawn(cmd.render.backend, &style, &view));
    let mut model = load_model(spec, &prepare)?;
    apply_texture(&mut model, cmd.render.texture.as_deref())?;
    for w in &model.warnings {
        eprintln!("warning: {spec}: {w}");
    }
    if is_svg {
        let t = Instant::now();
        // Only the raster fill needs a GPU: plain vector output runs on the CPU alone.
        let (model, raster) = if crate::svg_out::needs_gpu(&cmd.svg) {
            let mut renderer = Renderer::new(&gpu_options(cmd.render.backend))?;
            let (m, png) = crate::svg_out::raster_fill(model, &mut renderer, &style, &view)?;
            (m, Some(png))
        } else {
            (model, None)
        };
        let r = crate::svg_out::write(&cmd.output, &model, raster, &style, &view, &cmd.svg)?;
        if !cmd.quiet {
            eprintln!(
                "wrote {} ({}x{}, {} visible pieces, {} hidden, {} band rings) in {:.0} ms \
                 (svg {:.0} ms)",
                cmd.output.display(),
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
        None => (
            Renderer::new(&gpu_options(cmd.render.backend))?,
            t_gpu.elapsed(),
        ),
    };
    let waited = t_gpu.elapsed();
    let (load_time, topology_time) = (model.load_time, model.topology_time);
    let mut scene = Scene::new(model, &mut renderer)?;
    let inkshade_gpu::Frame { image, report } = scene.frame(&mut renderer, &style, &view)?;
    let t_png = Instant::now();
    output::write_png(&cmd.output, image.width, image.height, &image.rgba8)?;
    let png = t_png.elapsed();
    let triangles = scene.model.prepared.mesh.triangle_count();
    if cmd.timings {
        let t = report.timings;
        let l = scene.line_stats();
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        eprintln!("adapter:    {}", renderer.adapter_summary());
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
        if let Some(why) = msaa_dropped(&renderer, &style) {
            eprintln!("note: {why}");
        }
        eprintln!(
            "wrote {} ({}x{}, {triangles} triangles) in {:.0} ms",
            cmd.output.display(),
            image.width,
            image.height,
            start.elapsed().as_secs_f64() * 1e3
        );
    }
    Ok(())
}
