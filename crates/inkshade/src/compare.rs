//! `inkshade compare`: the paper's comparison figure (Figs. 3-5) — Phong, toon, and toon with
//! stylized lines, side by side at the same camera, each panel captioned.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use inkshade_core::illum::ShadingModel;
use inkshade_core::style::Style;
use inkshade_core::topology::PrepareOptions;

use crate::gpu::{self, GpuStart};
use crate::model::load_model;
use crate::render_args::RenderArgs;
use crate::scene::Scene;
use crate::{caption, output};

/// Arguments of `inkshade compare`.
#[derive(Args, Debug)]
pub struct CompareArgs {
    /// A model file or built-in. Default: sphere, which reproduces the paper's Fig. 4.
    #[arg(value_name = "MODEL")]
    pub model: Option<String>,
    /// Output figure (.png).
    #[arg(short, long, value_name = "FIG.png", default_value = "compare.png")]
    pub output: PathBuf,
    /// Panels, comma-separated, left to right. Each is `phong`, `toon` or `lines` (lines only),
    /// optionally with `+lines`, e.g. `phong,toon,toon+lines` (the paper's a, b, c).
    #[arg(long, value_name = "LIST", default_value = "phong,toon,toon+lines")]
    pub panels: String,
    /// Caption band height in pixels (0: no captions).
    #[arg(long, value_name = "PX", default_value_t = 56)]
    pub caption_height: u32,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
    /// Camera, shading and line flags, applied to every panel (`--size` is per panel).
    #[command(flatten)]
    pub render: RenderArgs,
}

/// One panel of the figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Panel {
    /// Shading model, or `None` for lines only.
    pub shading: Option<ShadingModel>,
    /// Whether stylized lines are drawn.
    pub lines: bool,
}

impl Panel {
    /// Parses `phong`, `toon`, `lines`, `phong+lines` or `toon+lines`.
    pub fn parse(s: &str) -> Result<Panel> {
        let s = s.trim().to_ascii_lowercase();
        let (base, lines) = match s.strip_suffix("+lines") {
            Some(b) => (b, true),
            None => (s.as_str(), false),
        };
        let shading = match base {
            "phong" => Some(ShadingModel::Phong),
            "toon" => Some(ShadingModel::Toon),
            "lines" | "none" => None,
            _ => bail!(
                "--panels: unknown panel `{s}`; use phong, toon or lines, optionally with \
                 +lines (e.g. toon+lines)"
            ),
        };
        Ok(Panel {
            shading,
            lines: lines || shading.is_none(),
        })
    }

    /// The panel's caption without its letter.
    pub fn caption(&self) -> &'static str {
        match (self.shading, self.lines) {
            (Some(ShadingModel::Phong), false) => "Phong illumination model",
            (Some(ShadingModel::Phong), true) => "Phong + stylized lines",
            (Some(ShadingModel::Toon), false) => "Toon illumination model",
            (Some(ShadingModel::Toon), true) => "Toon + stylized lines",
            (None, _) => "Stylized lines",
        }
    }

    /// `base` adjusted for this panel.
    pub fn style(&self, base: &Style) -> Style {
        let mut s = base.clone();
        if let Some(m) = self.shading {
            s.shading.shading = m;
        }
        s.lines.enabled = self.lines;
        s
    }
}

/// Runs `inkshade compare`.
pub fn run(args: &CompareArgs) -> Result<()> {
    let panels = args
        .panels
        .split(',')
        .filter(|p| !p.trim().is_empty())
        .map(Panel::parse)
        .collect::<Result<Vec<_>>>()?;
    if panels.is_empty() || panels.len() > 26 {
        bail!("--panels needs 1 to 26 panels, e.g. phong,toon,toon+lines");
    }
    if !args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        bail!(
            "{}: compare writes PNG; name the output FIG.png",
            args.output.display()
        );
    }
    let base = args.render.style()?;
    let view = args.render.view()?;
    // The panels choose their own shading and lines; only the camera flags can be moot.
    crate::render_args::warn_once(args.render.camera.unused());
    let (pw, ph) = view.size;
    let cap = args.caption_height;
    let fig_w = pw as u64 * panels.len() as u64;
    let fig_h = ph as u64 + cap as u64;
    if fig_w > 32768 || fig_h > 32768 {
        bail!("the figure would be {fig_w}x{fig_h} pixels; use a smaller --size or fewer panels");
    }
    let (fig_w, fig_h) = (fig_w as u32, fig_h as u32);
    let spec = args.model.as_deref().unwrap_or("sphere");
    let gpu = GpuStart::spawn(args.render.backend, &base, &view);
    let texture = args.render.texture.as_deref();
    let mut model = load_model(spec, texture, &PrepareOptions::default())?;
    model.print_texture_warning();
    model.apply_style(&base)?;
    let (mut renderer, _) = gpu.join()?;
    let mut scene = Scene::new(model, &mut renderer)?;

    let bg = view.background;
    let bg8 = [bg.x, bg.y, bg.z].map(|c| (inkshade_gpu::linear_to_srgb(c) * 255.0).round() as u8);
    let fig_bytes = fig_w as usize * fig_h as usize * 4;
    let mut fig = Vec::new();
    fig.try_reserve_exact(fig_bytes).map_err(|_| {
        anyhow::anyhow!(
            "the {fig_w}x{fig_h} figure needs {} MiB of memory, which cannot be allocated; use \
             a smaller --size or fewer panels",
            fig_bytes >> 20
        )
    })?;
    fig.resize(fig_bytes, 0u8);
    for px in fig.chunks_exact_mut(4) {
        px.copy_from_slice(&[bg8[0], bg8[1], bg8[2], (bg.w * 255.0).round() as u8]);
    }
    for (i, panel) in panels.iter().enumerate() {
        let style = panel.style(&base);
        let mut v = view;
        v.surface = panel.shading.is_some();
        let image = scene.frame(&mut renderer, &style, &v)?.image;
        let x0 = i as u32 * pw;
        for y in 0..ph {
            let src = (y * pw * 4) as usize..((y + 1) * pw * 4) as usize;
            let dst = ((y * fig_w + x0) * 4) as usize;
            fig[dst..dst + src.len()].copy_from_slice(&image.rgba8[src]);
        }
        if cap > 0 {
            let letter = (b'a' + i as u8) as char;
            caption::draw_centered(
                &mut fig,
                (fig_w, fig_h),
                (x0, ph, pw, cap),
                &format!("({letter}) {}", panel.caption()),
                [20, 20, 20],
            );
        }
    }
    output::write_png(&args.output, fig_w, fig_h, &fig)?;
    if !args.quiet {
        if let Some(why) = panels
            .iter()
            .find_map(|p| gpu::msaa_dropped(&renderer, &p.style(&base)))
        {
            eprintln!("note: {why}");
        }
        eprintln!(
            "wrote {} ({} panels of {pw}x{ph})",
            args.output.display(),
            panels.len()
        );
    }
    Ok(())
}
