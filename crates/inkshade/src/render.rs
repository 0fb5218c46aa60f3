//! `inkshade render`: one model to one image.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use inkshade_core::camera::Camera;
use inkshade_core::topology::PrepareOptions;
use inkshade_gpu::{BackendChoice, FrameOptions, GpuOptions, Renderer};

use crate::model::{Model, load_model};
use crate::output;
use crate::render_args::{BackendArg, RenderArgs};

/// The model `render` uses when none is given.
pub const DEFAULT_MODEL: &str = "knot";

/// Arguments of `inkshade render`.
#[derive(Args, Debug)]
pub struct RenderCmd {
    /// A model file (.obj, .ply, .stl, .gltf, .glb) or a built-in: sphere, torus, cube,
    /// cube-unwelded, knot, blob (`NAME:N` sets the resolution). Default: knot.
    #[arg(value_name = "MODEL")]
    pub model: Option<String>,
    /// Output image; the format follows the extension (.png).
    #[arg(short, long, value_name = "OUT.png", default_value = "inkshade.png")]
    pub output: PathBuf,
    /// Print per-stage timings.
    #[arg(long)]
    pub timings: bool,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
    #[command(flatten)]
    pub render: RenderArgs,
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
fn check_output(path: &Path) -> Result<()> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("png") => Ok(()),
        Some(other) => bail!(
            "{}: cannot write .{other} files; use a .png output",
            path.display()
        ),
        None => bail!(
            "{}: the output needs an extension that names the format (.png)",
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

/// Runs `inkshade render`.
pub fn run(cmd: &RenderCmd) -> Result<()> {
    let start = Instant::now();
    check_output(&cmd.output)?;
    let style = cmd.render.style()?;
    let cam_params = cmd.render.camera()?;
    let (width, height) = cmd.render.size;
    let spec = cmd.model.as_deref().unwrap_or(DEFAULT_MODEL);
    let mut model = load_model(spec, &PrepareOptions::default())?;
    apply_texture(&mut model, cmd.render.texture.as_deref())?;
    for w in &model.warnings {
        eprintln!("warning: {spec}: {w}");
    }
    let t_gpu = Instant::now();
    let mut renderer = Renderer::new(&gpu_options(cmd.render.backend))?;
    let init = t_gpu.elapsed();
    let mesh = &model.prepared.mesh;
    let bounds = mesh
        .bounds()
        .with_context(|| format!("{spec}: the model has no triangles"))?;
    let gpu_mesh = renderer.upload(mesh)?;
    let camera = Camera::frame(bounds, &cam_params, width, height);
    let opts = FrameOptions {
        width,
        height,
        background: cmd.render.background.to_array(),
    };
    let image = renderer.render(&gpu_mesh, &camera, &style.shading, &opts)?;
    let t_png = Instant::now();
    output::write_png(&cmd.output, image.width, image.height, &image.rgba8)?;
    let png = t_png.elapsed();
    if cmd.timings {
        let t = renderer.last_timings();
        eprintln!("adapter:   {}", renderer.adapter_summary());
        eprintln!("load:      {:8.1} ms", model.load_time.as_secs_f64() * 1e3);
        eprintln!("topology:  {:8.1} ms", model.topology_time.as_secs_f64() * 1e3);
        eprintln!("gpu init:  {:8.1} ms", init.as_secs_f64() * 1e3);
        eprintln!("upload:    {:8.1} ms", gpu_mesh.upload_time().as_secs_f64() * 1e3);
        eprintln!("render:    {:8.1} ms", t.render.as_secs_f64() * 1e3);
        eprintln!("readback:  {:8.1} ms", t.readback.as_secs_f64() * 1e3);
        eprintln!("png:       {:8.1} ms", png.as_secs_f64() * 1e3);
        eprintln!("total:     {:8.1} ms", start.elapsed().as_secs_f64() * 1e3);
    }
    if !cmd.quiet {
        eprintln!(
            "wrote {} ({width}x{height}, {} triangles) in {:.0} ms",
            cmd.output.display(),
            mesh.triangle_count(),
            start.elapsed().as_secs_f64() * 1e3
        );
    }
    Ok(())
}
