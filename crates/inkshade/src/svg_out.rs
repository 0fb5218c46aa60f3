//! SVG output for `inkshade render MODEL -o OUT.svg`: the same strokes as the raster path, with
//! exact (ray-cast) hidden-line removal, optionally over the raster shading or vector bands.

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use glam::{Vec3, Vec4};
use inkshade_core::bands::{BandField, BandOptions, BandSpec};
use inkshade_core::bvh::Bvh;
use inkshade_core::illum::{Evaluate, specular_dot};
use inkshade_core::line_sets::LineSetPass;
use inkshade_core::style::Style;
use inkshade_core::svg::{
    BandLayer, HiddenLines, LineMode, SvgOptions, SvgRender, render_svg, render_svg_sets,
};
use inkshade_gpu::Renderer;

use crate::model::Model;
use crate::output;
use crate::scene::{Scene, View, camera_for};

/// `--svg-fill`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SvgFill {
    /// Lines only (default).
    None,
    /// The toon shading as an embedded PNG under the lines.
    Raster,
    /// The visible toon regions as closed vector polygons (shadow, lit, highlight), merged per
    /// band and material colour.
    Bands,
}

/// `--hidden-lines`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum HiddenArg {
    /// Hidden lines are removed (default).
    None,
    /// Hidden lines are drawn thin and dashed, under the visible ones.
    Dashed,
}

/// SVG-only flags.
#[derive(Args, Debug, Clone)]
pub struct SvgArgs {
    /// What goes under the lines in SVG output.
    #[arg(long, value_enum, default_value_t = SvgFill::None, help_heading = "SVG")]
    pub svg_fill: SvgFill,
    /// Plain constant-width centre lines, merged and ordered to cut pen-up travel.
    #[arg(long, help_heading = "SVG")]
    pub svg_plotter: bool,
    /// Whether lines hidden by the surface are written (dashed) or removed. A style with line
    /// sets chooses per set instead (`visibility = "hidden"`).
    #[arg(long, value_enum, default_value_t = HiddenArg::None, help_heading = "SVG")]
    pub hidden_lines: HiddenArg,
}

/// The SVG flags given for a raster (PNG, GIF) output, where they change nothing, each as a
/// sentence for a warning.
pub fn unused_for_raster(args: &SvgArgs, output: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (flag, given) in [
        ("--svg-fill", args.svg_fill != SvgFill::None),
        ("--svg-plotter", args.svg_plotter),
        ("--hidden-lines", args.hidden_lines != HiddenArg::None),
    ] {
        if given {
            out.push(format!(
                "{flag} has no effect on {output} output; it applies to .svg files"
            ));
        }
    }
    out
}

/// Whether this SVG needs the GPU (only the raster fill does).
pub fn needs_gpu(args: &SvgArgs) -> bool {
    args.svg_fill == SvgFill::Raster
}

/// The toon image without lines, as PNG bytes, for `--svg-fill raster` (the vector lines go
/// over it).
pub fn raster_fill(
    model: Model,
    renderer: &mut Renderer,
    style: &Style,
    view: &View,
) -> Result<(Model, Vec<u8>)> {
    let mut plain = style.clone();
    plain.lines.enabled = false;
    let mut scene = Scene::new(model, renderer)?;
    let image = scene.frame(renderer, &plain, view)?.image;
    let mut png = Vec::new();
    output::encode_png(&mut png, image.width, image.height, &image.rgba8)?;
    Ok((scene.model, png))
}

/// Renders `model` as SVG into `path`, on the CPU (exact visibility by ray casts). Lines are
/// always drawn: an SVG is a line drawing.
pub fn write(
    path: &std::path::Path,
    model: &Model,
    raster_png: Option<Vec<u8>>,
    style: &Style,
    view: &View,
    args: &SvgArgs,
) -> Result<SvgRender> {
    let bvh = Bvh::build(&model.prepared.mesh);
    write_frame(
        path,
        model,
        &bvh,
        raster_png,
        style,
        view,
        args,
        &mut LineSetPass::new(),
    )
}

/// [`write`](fn@write) as one frame of an animation: `bvh` is [`Bvh::build`] of the model's
/// mesh, built once for all frames; `linework` carries the previous frame's facing (for
/// `facing_hysteresis_deg`) and its buffers.
#[allow(clippy::too_many_arguments)]
pub fn write_frame(
    path: &std::path::Path,
    model: &Model,
    bvh: &Bvh,
    raster_png: Option<Vec<u8>>,
    style: &Style,
    view: &View,
    args: &SvgArgs,
    linework: &mut LineSetPass,
) -> Result<SvgRender> {
    let mut style = style.clone();
    style.lines.enabled = true;
    let with_sets = !style.lines.sets.is_empty();
    if with_sets && args.hidden_lines != HiddenArg::None {
        anyhow::bail!(
            "--hidden-lines: this style has line sets, which choose their own visibility; add a \
             [[lines.set]] with visibility = \"hidden\" (as the `technical` preset does) or \
             drop the flag"
        );
    }
    let style = crate::scene::style_for(model, &style, view).into_owned();
    let mesh = &model.prepared.mesh;
    let topo = &model.prepared.topology;
    let camera = camera_for(model, view);
    linework
        .strokes(mesh, topo, &camera, &style.shading, &style.lines)
        .with_context(|| format!("{}: line extraction", model.spec))?;
    crate::scene::print_warnings(linework);
    let scale = style.lines.width_scale(height_of(view));
    let sh = &style.shading;

    // The band field, from the same light and normals as the shading: per pixel (the
    // interpolated, renormalized normal, as the raster's default evaluation) or per vertex
    // (`--evaluate vertex`: the vertex values, interpolated linearly).
    let l = camera.light_world(sh);
    let normals: Vec<Vec3> = match &mesh.normals {
        Some(n) => n.clone(),
        None => vec![Vec3::Z; mesh.vertex_count()],
    };
    let bands = sh.effective_bands();
    let thresholds: Vec<f32> = bands.iter().map(|b| b.threshold).collect();
    let (diffuse, spec): (Vec<f32>, Vec<f32>) = match sh.evaluate {
        Evaluate::Pixel => (Vec::new(), Vec::new()),
        Evaluate::Vertex => (
            normals.iter().map(|n| l.dot(*n)).collect(),
            mesh.positions
                .iter()
                .zip(&normals)
                .map(|(p, n)| specular_dot(sh.specular, *n, l, camera.view_dir_at(*p)))
                .collect(),
        ),
    };
    let field = match sh.evaluate {
        Evaluate::Pixel => BandField::Pixel {
            normals: &normals,
            light: l,
            highlight: sh
                .specular_enabled
                .then_some((sh.specular, sh.specular_threshold)),
        },
        Evaluate::Vertex => BandField::Vertex {
            diffuse: &diffuse,
            highlight: sh
                .specular_enabled
                .then_some((spec.as_slice(), sh.specular_threshold)),
        },
    };
    let has_highlight = field.has_highlight();
    let band_count = thresholds.len() + 1 + usize::from(has_highlight);
    let mut colors = Vec::with_capacity(mesh.materials.len() * band_count);
    for m in &mesh.materials {
        let base = m.base_color.truncate();
        let a = sh.ambient_light * sh.ambient_material.unwrap_or(base);
        let d = sh.diffuse_light * sh.diffuse_material.unwrap_or(base);
        colors.push(a.extend(1.0));
        for b in &bands {
            colors.push((a + b.color * d).extend(1.0));
        }
        if has_highlight {
            let lit = a + bands.last().map_or(Vec3::ONE, |b| b.color) * d;
            colors.push((lit + sh.specular_light * sh.specular_material).extend(1.0));
        }
    }
    let colors: Vec<Vec4> = colors
        .into_iter()
        .map(|c| c.clamp(Vec4::ZERO, Vec4::ONE))
        .collect();

    let (width, height) = view.size;
    let bg = view.background;
    let title = format!("inkshade: {}", model.spec);
    let opts = {
        let mut o = SvgOptions::default();
        o.width = width;
        o.height = height;
        if let Some(set) = linework.sets().first() {
            o.style = set.style;
        }
        o.hidden_width_px *= scale;
        o.hidden_dash = o.hidden_dash.map(|d| d * scale);
        o.mode = if args.svg_plotter {
            LineMode::Plotter
        } else {
            LineMode::Strokes
        };
        o.hidden = match args.hidden_lines {
            HiddenArg::None => HiddenLines::None,
            HiddenArg::Dashed => HiddenLines::Dashed,
        };
        o.background = (bg.w > 0.0).then_some(bg);
        o.raster_png = raster_png.as_deref();
        o.bands = (args.svg_fill == SvgFill::Bands).then(|| BandLayer {
            spec: BandSpec {
                field,
                thresholds: &thresholds,
            },
            colors: &colors,
            options: BandOptions::default(),
        });
        o.title = Some(&title);
        o
    };
    let result = if with_sets {
        render_svg_sets(mesh, topo, bvh, linework.sets(), &camera, &opts)
    } else {
        // The implicit set: exactly the single-style output, with `--hidden-lines`.
        let set = linework
            .sets()
            .first()
            .context("no line set was made (this is a bug)")?;
        render_svg(mesh, topo, bvh, &set.strokes, &camera, &opts, &set.widths)
    }
    .with_context(|| format!("{}: SVG output", model.spec))?;
    output::write_atomic(path, |out| {
        out.write_all(result.svg.as_bytes())?;
        Ok(())
    })
    .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(result)
}

/// The image height of `view`, which sets the width scale of reference units.
fn height_of(view: &View) -> u32 {
    view.size.1
}
