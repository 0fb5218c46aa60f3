//! A small command line around [`inkshade_viewer::run`], for trying the viewer and for the smoke
//! test: `cargo run -p inkshade-viewer --example view -- MODEL [--frames N] [--screenshot OUT.png]
//! [--shot-size WxH] [--spin] [--stats] [--size WxH] [--no-panel] [--no-lines] [--style PRESET|FILE]
//! [--backend auto|vulkan|gl]`.

use std::path::PathBuf;
use std::process::ExitCode;

use inkshade_core::style::Style;
use inkshade_gpu::BackendChoice;
use inkshade_viewer::{ViewerOptions, run};

fn size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("`{s}` is not a size; write WIDTHxHEIGHT, e.g. 1280x720"))?;
    let side = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|_| format!("`{v}` in `{s}` is not a whole number of pixels"))
    };
    Ok((side(w)?, side(h)?))
}

fn parse(args: &[String]) -> Result<ViewerOptions, String> {
    let mut opts = ViewerOptions::default();
    let mut no_lines = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |name: &str| {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{name} needs a value"))
        };
        match a.as_str() {
            "--frames" => {
                let v = value("--frames")?;
                opts.frames = Some(
                    v.parse()
                        .map_err(|_| format!("--frames {v}: not a number"))?,
                );
            }
            "--screenshot" => opts.screenshot = Some(PathBuf::from(value("--screenshot")?)),
            "--shot-size" => opts.screenshot_size = Some(size(&value("--shot-size")?)?),
            "--size" => opts.size = size(&value("--size")?)?,
            "--spin" => opts.spin = true,
            "--stats" => opts.stats = true,
            "--no-panel" => opts.panel = false,
            "--no-lines" => no_lines = true,
            "--style" => {
                let v = value("--style")?;
                opts.style = Style::load(&v).map_err(|e| e.to_string())?;
                opts.style.lines.enabled = true;
            }
            "--backend" => {
                opts.backend = match value("--backend")?.as_str() {
                    "auto" => BackendChoice::Auto,
                    "vulkan" => BackendChoice::Vulkan,
                    "gl" => BackendChoice::Gl,
                    other => return Err(format!("--backend {other}: use auto, vulkan or gl")),
                }
            }
            flag if flag.starts_with("--") => return Err(format!("unknown flag {flag}")),
            model => opts.model = model.to_owned(),
        }
    }
    if no_lines {
        opts.style.lines.enabled = false;
    }
    Ok(opts)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = parse(&args).and_then(|o| run(o).map_err(|e| e.to_string()));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
