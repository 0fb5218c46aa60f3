//! `inkshade turntable`: the model spinning about the vertical axis, silhouettes recomputed
//! for every frame as the paper requires.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use inkshade_core::topology::PrepareOptions;

use crate::model::load_model;
use crate::output;
use crate::render::{GpuStart, apply_texture};
use crate::render_args::RenderArgs;
use crate::scene::Scene;

/// Arguments of `inkshade turntable`.
#[derive(Args, Debug)]
pub struct TurntableArgs {
    /// A model file or built-in. Default: knot.
    #[arg(value_name = "MODEL")]
    pub model: Option<String>,
    /// Output: `OUT.gif`, `OUT.png` (an animated PNG), or a folder ending in `/` for numbered
    /// PNG frames (`frame_0000.png`, ...).
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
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

enum Sink {
    Gif,
    Apng,
    Folder(PathBuf),
}

fn sink_for(path: &Path) -> Result<Sink> {
    let s = path.to_string_lossy();
    if s.ends_with('/') || s.ends_with(std::path::MAIN_SEPARATOR) || path.is_dir() {
        return Ok(Sink::Folder(path.to_path_buf()));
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
    let sink = sink_for(&args.output)?;
    let style = args.render.style()?;
    let view = args.render.view()?;
    let spec = args
        .model
        .as_deref()
        .unwrap_or(crate::render::DEFAULT_MODEL);
    let gpu = GpuStart::spawn(args.render.backend, &style, &view);
    let mut model = load_model(spec, &PrepareOptions::default())?;
    apply_texture(&mut model, args.render.texture.as_deref())?;
    let (mut renderer, _) = gpu.join()?;
    let mut scene = Scene::new(model, &mut renderer)?;

    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // A second handler cannot be installed (e.g. in tests); then Ctrl-C just kills us,
        // which still leaves no partial file because outputs are renamed into place.
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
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
    let mut render_frame = |k: u32| -> Result<Vec<u8>> {
        if stop.load(Ordering::SeqCst) {
            bail!("interrupted: no output was written");
        }
        let mut v = view;
        v.camera.yaw_deg = view.camera.yaw_deg + k as f32 * 360.0 / total as f32;
        let image = scene.frame(&mut renderer, &style, &v)?;
        bar.inc(1);
        Ok(image.rgba8)
    };
    match &sink {
        Sink::Folder(dir) => {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("{}: cannot create the folder", dir.display()))?;
            for k in first..end {
                let rgba = render_frame(k)?;
                output::write_png(&dir.join(format!("frame_{k:04}.png")), w, h, &rgba)?;
            }
        }
        Sink::Gif => {
            if w > u16::MAX as u32 || h > u16::MAX as u32 {
                bail!("GIF frames are at most 65535 pixels on a side");
            }
            output::write_atomic(&args.output, |out| {
                let mut enc =
                    gif::Encoder::new(out, w as u16, h as u16, &[]).context("GIF header")?;
                enc.set_repeat(gif::Repeat::Infinite).context("GIF loop")?;
                for k in first..end {
                    let mut rgba = render_frame(k)?;
                    let mut frame = gif::Frame::from_rgba_speed(w as u16, h as u16, &mut rgba, 10);
                    frame.delay = (100 / args.fps).max(1) as u16;
                    enc.write_frame(&frame).context("GIF frame")?;
                }
                Ok(())
            })
            .with_context(|| format!("cannot write {}", args.output.display()))?;
        }
        Sink::Apng => {
            output::write_atomic(&args.output, |out| {
                let mut enc = png::Encoder::new(out, w, h);
                enc.set_color(png::ColorType::Rgba);
                enc.set_depth(png::BitDepth::Eight);
                enc.set_compression(png::Compression::Fast);
                enc.set_animated(count as u32, 0).context("APNG header")?;
                enc.set_frame_delay(1, args.fps as u16)
                    .context("APNG timing")?;
                let mut wr = enc.write_header().context("PNG header")?;
                for k in first..end {
                    let rgba = render_frame(k)?;
                    wr.write_image_data(&rgba).context("APNG frame")?;
                }
                wr.finish().context("PNG end")?;
                Ok(())
            })
            .with_context(|| format!("cannot write {}", args.output.display()))?;
        }
    }
    bar.finish_and_clear();
    if !args.quiet {
        let secs = start.elapsed().as_secs_f64();
        eprintln!(
            "wrote {} ({count} frames of {w}x{h}) in {secs:.2} s ({:.1} frames/s)",
            args.output.display(),
            count as f64 / secs.max(1e-9)
        );
    }
    Ok(())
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
