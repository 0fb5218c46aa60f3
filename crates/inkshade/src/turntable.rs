//! `inkshade turntable`: the model spinning about the vertical axis, silhouettes recomputed
//! for every frame as the paper requires.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use inkshade_core::bvh::Bvh;
use inkshade_core::camera::Camera;
use inkshade_core::stability::{self, FrameChange, LineMask, max_motion_px};
use inkshade_core::style::Style;
use inkshade_core::topology::PrepareOptions;
use inkshade_gpu::Renderer;

use crate::gpu::{self, GpuStart};
use crate::model::{DEFAULT_MODEL, load_model};
use crate::output;
use crate::render_args::RenderArgs;
use crate::scene::{Scene, View};
use crate::svg_out::{self, SvgArgs};

/// Arguments of `inkshade turntable`.
#[derive(Args, Debug)]
pub struct TurntableArgs {
    /// A model file or built-in. Default: knot.
    #[arg(value_name = "MODEL")]
    pub model: Option<String>,
    /// Output: `OUT.gif`, `OUT.png` (an animated PNG), or a folder ending in `/` for numbered
    /// frames (`frame_0000.png`, ..., or `frame_0000.svg` with `--format svg`).
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
    /// Frame files in a folder output: PNG images, or SVG line drawings with exact hidden-line
    /// removal (the `--svg-*` and `--hidden-lines` flags apply).
    #[arg(long, value_enum, default_value_t = FrameFormat::Png)]
    pub format: FrameFormat,
    /// Frames in a full turn (`N`), or a slice `A..B` of the turn (frames A to B-1, for render
    /// farms; the turn has `--total` frames).
    #[arg(long, value_name = "N|A..B", default_value = "36")]
    pub frames: String,
    /// Frames in the full turn when `--frames` is a slice. Default: B.
    #[arg(long, value_name = "N")]
    pub total: Option<u32>,
    /// Frames per second of the animation (GIF and APNG timing).
    #[arg(long, default_value_t = 24)]
    pub fps: u32,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
    /// Measure the temporal stability of the lines: renders every frame's lines once more
    /// (black on white, hidden lines removed) and reports the share of line pixels that
    /// change between consecutive frames, the share the motion explains, and the rest,
    /// flicker (see the README). Lines are measured even when the frames show none.
    #[arg(long)]
    pub stability: bool,
    /// With --stability, also write one CSV row per frame pair to this file.
    #[arg(long, value_name = "FILE.csv", requires = "stability")]
    pub stability_csv: Option<PathBuf>,
    /// SVG frame options (with `--format svg`).
    #[command(flatten)]
    pub svg: SvgArgs,
    /// Camera, shading and line flags (`--yaw` is the first frame's angle).
    #[command(flatten)]
    pub render: RenderArgs,
}

/// The frames to render: `(first, end, total)`.
pub fn parse_frames(spec: &str, total: Option<u32>) -> Result<(u32, u32, u32)> {
    let bad =
        || anyhow::anyhow!("--frames `{spec}`: write a frame count N or a slice A..B (e.g. 0..36)");
    let (a, b) = match spec.split_once("..") {
        Some((a, b)) => (
            a.trim().parse::<u32>().map_err(|_| bad())?,
            b.trim().parse::<u32>().map_err(|_| bad())?,
        ),
        None => (0, spec.trim().parse::<u32>().map_err(|_| bad())?),
    };
    if b <= a {
        bail!("--frames `{spec}`: the slice is empty (B must be greater than A)");
    }
    let n = total.unwrap_or(b);
    if n == 0 || b > n {
        bail!("--frames `{spec}`: the turn has {n} frames, so the slice must end at {n} or before");
    }
    if n > 100_000 {
        bail!("--frames: {n} frames is too many (at most 100000)");
    }
    Ok((a, b, n))
}

/// `--format`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FrameFormat {
    /// PNG images.
    Png,
    /// SVG line drawings.
    Svg,
}

enum Sink {
    Gif,
    Apng,
    Folder(PathBuf),
    SvgFolder(PathBuf),
}

fn sink_for(path: &Path, format: FrameFormat) -> Result<Sink> {
    let s = path.to_string_lossy();
    if s.ends_with('/') || s.ends_with(std::path::MAIN_SEPARATOR) || path.is_dir() {
        return Ok(match format {
            FrameFormat::Png => Sink::Folder(path.to_path_buf()),
            FrameFormat::Svg => Sink::SvgFolder(path.to_path_buf()),
        });
    }
    if format == FrameFormat::Svg {
        bail!(
            "{}: SVG frames go to a folder; end OUT with / (e.g. -o frames/ --format svg)",
            path.display()
        );
    }
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("gif") => Ok(Sink::Gif),
        Some("png") => Ok(Sink::Apng),
        _ => bail!(
            "{}: choose OUT.gif, OUT.png (animated PNG) or a folder ending in / for PNG frames",
            path.display()
        ),
    }
}

/// Runs `inkshade turntable`.
pub fn run(args: &TurntableArgs) -> Result<()> {
    let (first, end, total) = parse_frames(&args.frames, args.total)?;
    if args.fps == 0 || args.fps > 100 {
        bail!("--fps {} must be 1 to 100", args.fps);
    }
    let sink = sink_for(&args.output, args.format)?;
    let style = args.render.style()?;
    // Framed on the bounding cylinder about the up axis unless `--fit outline`: the same
    // distance at every yaw.
    let view = View {
        turntable: args.render.camera.fit != Some(crate::render_args::FitArg::Outline),
        ..args.render.view()?
    };
    let spec = args.model.as_deref().unwrap_or(DEFAULT_MODEL);
    let mut warnings = args.render.unused(&style, true);
    if args.format != FrameFormat::Svg {
        warnings.extend(svg_out::unused_for_raster(&args.svg, "GIF and PNG"));
    }
    crate::render_args::warn_once(warnings);
    let gpu = GpuStart::spawn(args.render.backend, &style, &view);
    let texture = args.render.texture.as_deref();
    let mut model = load_model(spec, texture, &PrepareOptions::default())?;
    model.print_texture_warning();
    model.apply_style(&style)?;
    let (mut renderer, _) = gpu.join()?;
    let mut scene = Scene::new(model, &mut renderer)?;

    let count = (end - first) as u64;
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::with_draw_target(Some(count), ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} frames  {per_sec}  ETA {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    };
    let start = Instant::now();
    let (w, h) = view.size;
    let view_at = |k: u32| {
        let mut v = view;
        v.camera.yaw_deg = view.camera.yaw_deg + k as f32 * 360.0 / total as f32;
        v
    };
    let mut stability = args.stability.then(|| Stability::new(&style));
    // With facing hysteresis, a frame's lines depend on the frames before it: a slice first
    // runs the line extraction of the frames it skips (milliseconds each), so that it matches
    // the same frames of a full run exactly.
    if style.lines.facing_hysteresis_deg > 0.0 {
        for k in 0..first {
            if crate::signals::interrupted() {
                bail!("interrupted before the first frame");
            }
            scene.advance_lines(&style, &view_at(k))?;
        }
    }
    if let Sink::SvgFolder(dir) = &sink {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create the folder", dir.display()))?;
        let mut plain = style.clone();
        plain.lines.enabled = false;
        // One hierarchy for every frame: the mesh does not move, only the camera.
        let bvh = Bvh::build(&scene.model.prepared.mesh);
        for k in first..end {
            if crate::signals::interrupted() {
                bail!("interrupted after {} frames", k - first);
            }
            let v = view_at(k);
            // Only the raster fill needs the GPU; the lines are exact, on the CPU.
            let raster = if svg_out::needs_gpu(&args.svg) {
                let image = scene.frame(&mut renderer, &plain, &v)?.image;
                let mut png = Vec::new();
                output::encode_png(&mut png, image.width, image.height, &image.rgba8)?;
                Some(png)
            } else {
                None
            };
            let path = dir.join(format!("frame_{k:04}.svg"));
            let (model, linework) = scene.model_and_linework();
            svg_out::write_frame(&path, model, &bvh, raster, &style, &v, &args.svg, linework)?;
            if let Some(st) = stability.as_mut() {
                st.add(k, &mut scene, &mut renderer, &v)?;
            }
            bar.inc(1);
        }
    } else {
        // Frames are encoded on a second thread while the next one renders (GIF quantization
        // and PNG compression take about as long as a small frame on a software GPU).
        let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<u8>>(2);
        let encoder = Encoder {
            sink: &sink,
            output: &args.output,
            size: (w, h),
            first,
            count: count as u32,
            fps: args.fps,
        };
        std::thread::scope(|sc| -> Result<()> {
            let enc = sc.spawn(move || encoder.run(rx));
            let mut rendered = Ok(());
            for k in first..end {
                if crate::signals::interrupted() {
                    rendered = Err(anyhow::anyhow!("interrupted: no output was written"));
                    break;
                }
                let v = view_at(k);
                let frame = scene
                    .frame(&mut renderer, &style, &v)
                    .map(|f| f.image.rgba8);
                let frame = match frame {
                    Ok(f) => f,
                    Err(e) => {
                        rendered = Err(e);
                        break;
                    }
                };
                if let Some(st) = stability.as_mut()
                    && let Err(e) = st.add(k, &mut scene, &mut renderer, &v)
                {
                    rendered = Err(e);
                    break;
                }
                // A closed channel means the encoder failed; its error is reported below.
                if tx.send(frame).is_err() {
                    break;
                }
                bar.inc(1);
            }
            drop(tx);
            let encoded = match enc.join() {
                Ok(r) => r,
                Err(_) => Err(anyhow::anyhow!("the frame encoder stopped unexpectedly")),
            };
            // A render error explains an encoder that got too few frames, so it comes first.
            rendered.and(encoded)
        })?;
    }
    bar.finish_and_clear();
    if !args.quiet {
        if let Some(why) = gpu::msaa_dropped(&renderer, &style) {
            eprintln!("note: {why}");
        }
        let secs = start.elapsed().as_secs_f64();
        eprintln!(
            "wrote {} ({count} frames of {w}x{h}) in {secs:.2} s ({:.1} frames/s)",
            args.output.display(),
            count as f64 / secs.max(1e-9)
        );
    }
    if let Some(st) = &stability {
        // The report is the point of --stability, so it is printed even with --quiet.
        eprintln!("{}", st.summary(360.0 / total as f32));
        if let Some(path) = &args.stability_csv {
            output::write_atomic(path, |out| st.write_csv(out))
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
    }
    Ok(())
}

/// Writes the raster frames of a turntable as they arrive, in order.
struct Encoder<'a> {
    sink: &'a Sink,
    output: &'a Path,
    size: (u32, u32),
    first: u32,
    count: u32,
    fps: u32,
}

impl Encoder<'_> {
    /// Consumes `count` frames from `rx`. GIF and APNG go to one file written atomically: when
    /// fewer frames arrive (an error or Ctrl-C upstream), nothing is written. Folder frames
    /// are each written atomically as they come.
    fn run(self, rx: std::sync::mpsc::Receiver<Vec<u8>>) -> Result<()> {
        let (w, h) = self.size;
        let short = |got: u32| {
            anyhow::anyhow!(
                "stopped after {got} of {} frames: no output was written",
                self.count
            )
        };
        match self.sink {
            Sink::Folder(dir) => {
                std::fs::create_dir_all(dir)
                    .with_context(|| format!("{}: cannot create the folder", dir.display()))?;
                for (i, rgba) in rx.iter().enumerate() {
                    let k = self.first + i as u32;
                    output::write_png(&dir.join(format!("frame_{k:04}.png")), w, h, &rgba)?;
                }
                Ok(())
            }
            Sink::Gif => {
                if w > u16::MAX as u32 || h > u16::MAX as u32 {
                    bail!("GIF frames are at most 65535 pixels on a side");
                }
                output::write_atomic(self.output, |out| {
                    let mut enc =
                        gif::Encoder::new(out, w as u16, h as u16, &[]).context("GIF header")?;
                    enc.set_repeat(gif::Repeat::Infinite).context("GIF loop")?;
                    let mut got = 0;
                    for mut rgba in rx.iter() {
                        let mut frame =
                            gif::Frame::from_rgba_speed(w as u16, h as u16, &mut rgba, 10);
                        frame.delay = (100 / self.fps).max(1) as u16;
                        enc.write_frame(&frame).context("GIF frame")?;
                        got += 1;
                    }
                    if got < self.count {
                        return Err(short(got));
                    }
                    Ok(())
                })
                .with_context(|| format!("cannot write {}", self.output.display()))
            }
            Sink::Apng => output::write_atomic(self.output, |out| {
                let mut enc = png::Encoder::new(out, w, h);
                enc.set_color(png::ColorType::Rgba);
                enc.set_depth(png::BitDepth::Eight);
                enc.set_compression(png::Compression::Fast);
                enc.set_animated(self.count, 0).context("APNG header")?;
                enc.set_frame_delay(1, self.fps as u16)
                    .context("APNG timing")?;
                let mut wr = enc.write_header().context("PNG header")?;
                let mut got = 0;
                for rgba in rx.iter() {
                    wr.write_image_data(&rgba).context("APNG frame")?;
                    got += 1;
                }
                if got < self.count {
                    return Err(short(got));
                }
                wr.finish().context("PNG end")?;
                Ok(())
            })
            .with_context(|| format!("cannot write {}", self.output.display())),
            Sink::SvgFolder(_) => Ok(()),
        }
    }
}

/// `--stability`: line masks of consecutive frames and how they changed.
struct Stability {
    /// The frame's line style, drawn black on white without the surface.
    style: Style,
    prev: Option<(u32, LineMask, Camera)>,
    rows: Vec<(u32, FrameChange)>,
}

impl Stability {
    fn new(style: &Style) -> Self {
        let mut style = style.clone();
        style.lines.enabled = true;
        style.lines.color = glam::Vec4::new(0.0, 0.0, 0.0, 1.0);
        Self {
            style,
            prev: None,
            rows: Vec::new(),
        }
    }

    /// Renders frame `k`'s lines (view `v`) and compares them with the previous frame's.
    fn add(&mut self, k: u32, scene: &mut Scene, renderer: &mut Renderer, v: &View) -> Result<()> {
        let mut lines_only = *v;
        lines_only.surface = false;
        lines_only.background = glam::Vec4::ONE;
        let image = scene.frame(renderer, &self.style, &lines_only)?.image;
        let Some(mask) = LineMask::from_dark_lines(image.width, image.height, &image.rgba8) else {
            bail!("the line image has the wrong size");
        };
        let camera = scene.camera(&lines_only);
        if let Some((pk, prev, prev_camera)) = &self.prev
            && *pk + 1 == k
        {
            let positions = &scene.model.prepared.topology.welded_positions;
            let motion = max_motion_px(positions, prev_camera, &camera);
            if let Some(change) = stability::compare(prev, &mask, motion) {
                self.rows.push((k, change));
            }
        }
        self.prev = Some((k, mask, camera));
        Ok(())
    }

    /// The report: mean shares over all frame pairs and the worst frame.
    fn summary(&self, step_deg: f32) -> String {
        let n = self.rows.len();
        if n == 0 {
            return "stability: needs at least 2 frames".to_owned();
        }
        let mean = |f: fn(&FrameChange) -> f64| {
            100.0 * self.rows.iter().map(|(_, c)| f(c)).sum::<f64>() / n as f64
        };
        let worst = self
            .rows
            .iter()
            .max_by(|a, b| a.1.flicker_share().total_cmp(&b.1.flicker_share()));
        let (wk, wc) = worst.map_or((0, 0.0), |(k, c)| (*k, 100.0 * c.flicker_share()));
        let motion = self
            .rows
            .iter()
            .map(|(_, c)| c.motion_px)
            .fold(0.0, f32::max);
        format!(
            "stability over {n} frame pairs ({step_deg:.2} deg per frame, motion up to \
             {motion:.1} px): line pixels changed {:.2}% per frame, {:.2}% explained by \
             motion, flicker {:.3}% (worst {wc:.3}% at frame {wk})",
            mean(FrameChange::changed_share),
            mean(FrameChange::motion_share),
            mean(FrameChange::flicker_share),
        )
    }

    fn write_csv(&self, out: &mut dyn std::io::Write) -> Result<()> {
        writeln!(
            out,
            "frame,line_pixels,changed,flicker,motion_px,changed_share,flicker_share"
        )?;
        for (k, c) in &self.rows {
            writeln!(
                out,
                "{k},{},{},{},{:.3},{:.6},{:.6}",
                c.union,
                c.changed,
                c.flicker,
                c.motion_px,
                c.changed_share(),
                c.flicker_share()
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_specs() {
        assert_eq!(parse_frames("72", None).unwrap(), (0, 72, 72));
        assert_eq!(parse_frames("10..20", Some(72)).unwrap(), (10, 20, 72));
        assert_eq!(parse_frames("0..36", None).unwrap(), (0, 36, 36));
        assert!(parse_frames("20..10", None).is_err());
        assert!(parse_frames("0", None).is_err());
        assert!(parse_frames("10..80", Some(72)).is_err());
        assert!(parse_frames("x", None).is_err());
    }
}
