//! `inkshade bench`: per-stage timings on real models.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::Args;
use inkshade_core::camera::CameraParams;
use inkshade_core::illum::ShadingParams;
use inkshade_core::style::Style;
use inkshade_core::topology::PrepareOptions;
use inkshade_gpu::Renderer;
use serde::Serialize;

use crate::gpu;
use crate::model::load_model;
use crate::render_args::BackendArg;
use crate::scene::{Scene, View};

/// Arguments of `inkshade bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Models to time (files or built-ins). Default: bunny, Armadillo and armadillo-loop1 from
    /// $INKSHADE_MODELS (default ../shared/models), or built-ins when those are missing.
    #[arg(value_name = "MODEL")]
    pub models: Vec<String>,
    /// Frame size: `WxH`, or one number for a square.
    #[arg(long, value_name = "WxH", default_value = "1024x1024", value_parser = crate::args::size)]
    pub size: (u32, u32),
    /// Steady frames to time per model (the median is reported).
    #[arg(long, default_value_t = 10)]
    pub frames: usize,
    /// Also time lines (extraction, chaining, tessellation) and draw them.
    #[arg(long)]
    pub lines: bool,
    /// Which wgpu backend to use.
    #[arg(long, value_enum, default_value_t = BackendArg::Auto)]
    pub backend: BackendArg,
    /// Style (preset name or TOML file) to time; default: the default style.
    #[arg(long, value_name = "PRESET|FILE.toml")]
    pub style: Option<String>,
    /// Print JSON instead of a table.
    #[arg(long, conflicts_with = "markdown")]
    pub json: bool,
    /// Print one dated Markdown table with the adapter and this command line, in the form of
    /// `docs/performance.md`, instead of the per-model report.
    #[arg(long)]
    pub markdown: bool,
    /// Runs of `inkshade render MODEL -o FILE.png` timed end to end per model, as a separate
    /// process, as a user would run it (the median is reported; 0 skips them).
    #[arg(long, value_name = "N", default_value_t = 3)]
    pub process_runs: usize,
}

#[derive(Serialize, Default)]
struct Row {
    model: String,
    triangles: usize,
    load_ms: f64,
    topology_ms: f64,
    upload_ms: f64,
    first_frame_ms: f64,
    steady_render_ms: f64,
    /// Choosing the triangles to send (see `FrameTimings::cull`).
    steady_cull_ms: f64,
    steady_readback_ms: f64,
    steady_frame_ms: f64,
    /// Whether the steady frames culled back faces, and the triangles they sent to the GPU
    /// (main draw plus the redraw behind holes).
    culled: bool,
    triangles_sent: usize,
    png_ms: f64,
    line_edges: usize,
    strokes: usize,
    extract_ms: f64,
    chain_ms: f64,
    tessellate_ms: f64,
    edges_per_s: f64,
    process_ms: f64,
    process_measured_ms: Option<f64>,
}

/// The wall-clock time of `inkshade render spec -o TMP.png` in a child process (this very
/// binary), with the style and lines flags of the bench: the whole process as a user sees it,
/// start-up, the renderer's thread overlapping the load, and the atomic PNG write included.
fn measure_process(args: &BenchArgs, spec: &str) -> Result<f64> {
    let exe = std::env::current_exe().context("cannot find the inkshade binary")?;
    let out = std::env::temp_dir().join(format!("inkshade-bench-{}.png", std::process::id()));
    let mut cmd = std::process::Command::new(exe);
    cmd.args(["render", spec, "-q", "-o"]).arg(&out);
    cmd.arg("--size")
        .arg(format!("{}x{}", args.size.0, args.size.1));
    if args.lines {
        cmd.arg("--lines");
    }
    if let Some(style) = &args.style {
        cmd.args(["--style", style]);
    }
    cmd.arg("--backend").arg(match args.backend {
        BackendArg::Auto => "auto",
        BackendArg::Vulkan => "vulkan",
        BackendArg::Gl => "gl",
    });
    let t = Instant::now();
    let status = cmd.status().context("cannot start inkshade render")?;
    let elapsed = t.elapsed();
    let _ = std::fs::remove_file(&out);
    if !status.success() {
        anyhow::bail!("`inkshade render {spec}` failed ({status})");
    }
    Ok(ms(elapsed))
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn default_models() -> Vec<String> {
    let dir = std::env::var_os("INKSHADE_MODELS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("../shared/models"));
    let files = ["stanford-bunny.obj", "Armadillo.ply", "armadillo-loop1.ply"];
    let found: Vec<String> = files
        .iter()
        .map(|f| dir.join(f))
        .filter(|p| p.exists())
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    if found.is_empty() {
        eprintln!(
            "note: no models in {} (set INKSHADE_MODELS); timing built-ins instead",
            dir.display()
        );
        vec!["sphere:128".into(), "knot:256".into(), "sphere:600".into()]
    } else {
        found
    }
}

/// Runs `inkshade bench`.
pub fn run(args: &BenchArgs) -> Result<()> {
    let models = if args.models.is_empty() {
        default_models()
    } else {
        args.models.clone()
    };
    let (width, height) = args.size;
    let t_init = Instant::now();
    let mut renderer = gpu::start(args.backend)?;
    let init = t_init.elapsed();
    let verbose = !args.json && !args.markdown;
    if verbose {
        println!("adapter: {}", gpu::adapter_summary(&renderer));
        println!("gpu init (instance + adapter + device): {:.1} ms", ms(init));
        println!("size: {width}x{height}, {} steady frames", args.frames);
    }
    let base = match &args.style {
        Some(s) => Style::load(s)?,
        None => Style::default(),
    };
    let shading: ShadingParams = base.shading.clone();
    let mut rows = Vec::new();
    for spec in &models {
        let model = load_model(spec, None, &PrepareOptions::default())?;
        let edges = model.prepared.topology.edges.len();
        let mut row = Row {
            model: spec.clone(),
            triangles: model.prepared.mesh.triangle_count(),
            load_ms: ms(model.load_time),
            topology_ms: ms(model.topology_time),
            ..Row::default()
        };
        let mut scene = Scene::new(model, &mut renderer)?;
        row.upload_ms = ms(scene.upload_time());
        let view = View {
            camera: CameraParams::default(),
            up: inkshade_core::up_axis::UpChoice::Axis(inkshade_core::camera::UpAxis::Y),
            turntable: false,
            auto_creases: false,
            size: (width, height),
            background: glam::Vec4::ONE,
            surface: true,
        };
        let style = {
            let mut o = Style::default();
            o.shading = shading.clone();
            o.lines = {
                let mut o = base.lines.clone();
                o.enabled = args.lines;
                o
            };
            o
        };
        let frame = |renderer: &mut Renderer, scene: &mut Scene| -> Result<_> {
            let t = Instant::now();
            let image = scene.frame(renderer, &style, &view)?;
            Ok((image, t.elapsed()))
        };
        let (first_frame, first) = frame(&mut renderer, &mut scene)?;
        let image = first_frame.image;
        row.first_frame_ms = ms(first);
        let (mut render, mut readback, mut total) = (vec![], vec![], vec![]);
        let mut cull = vec![];
        let (mut extract, mut chain, mut tess) = (vec![], vec![], vec![]);
        let mut report = first_frame.report;
        for _ in 0..args.frames.max(1) {
            let (f, t) = frame(&mut renderer, &mut scene)?;
            report = f.report;
            let timings = report.timings;
            render.push(ms(timings.render));
            cull.push(ms(timings.cull));
            readback.push(ms(timings.readback));
            total.push(ms(t));
            let s = scene.line_stats();
            extract.push(ms(s.extract));
            chain.push(ms(s.chain));
            tess.push(ms(s.tessellate));
        }
        row.culled = report.culled;
        row.triangles_sent = report.drawn_triangles.iter().sum();
        row.steady_render_ms = median(render);
        row.steady_cull_ms = median(cull);
        row.steady_readback_ms = median(readback);
        row.steady_frame_ms = median(total);
        let t_png = Instant::now();
        let mut png = Vec::new();
        crate::output::encode_png(&mut png, image.width, image.height, &image.rgba8)?;
        row.png_ms = ms(t_png.elapsed());
        if args.lines {
            let s = scene.line_stats();
            row.line_edges = s.edges;
            row.strokes = s.strokes;
            row.extract_ms = median(extract);
            row.chain_ms = median(chain);
            row.tessellate_ms = median(tess);
            row.edges_per_s = edges as f64 / (row.extract_ms / 1e3).max(1e-9);
        }
        row.process_ms = row.load_ms
            + row.topology_ms
            + ms(init)
            + row.upload_ms
            + row.first_frame_ms
            + row.png_ms
            + row.extract_ms
            + row.chain_ms
            + row.tessellate_ms;
        if args.process_runs > 0 {
            let mut runs = Vec::with_capacity(args.process_runs);
            for _ in 0..args.process_runs {
                runs.push(measure_process(args, spec)?);
            }
            row.process_measured_ms = Some(median(runs));
        }
        if verbose {
            println!();
            println!("{} ({} triangles)", row.model, row.triangles);
            println!("  load            {:8.1} ms", row.load_ms);
            println!("  topology        {:8.1} ms", row.topology_ms);
            println!("  upload          {:8.1} ms", row.upload_ms);
            println!("  first frame     {:8.1} ms", row.first_frame_ms);
            println!(
                "  steady frame    {:8.1} ms (cull {:.1}, render {:.1}, readback {:.1})",
                row.steady_frame_ms,
                row.steady_cull_ms,
                row.steady_render_ms,
                row.steady_readback_ms
            );
            println!(
                "  triangles sent  {} of {} ({})",
                row.triangles_sent,
                row.triangles,
                if row.culled {
                    "back faces culled"
                } else {
                    "not culled"
                }
            );
            println!("  png encode      {:8.1} ms", row.png_ms);
            if args.lines {
                println!(
                    "  lines           {} edges, {} strokes; extract {:.2} ms ({:.0} M edges/s), \
                     chain {:.2} ms, tessellate {:.2} ms",
                    row.line_edges,
                    row.strokes,
                    row.extract_ms,
                    row.edges_per_s / 1e6,
                    row.chain_ms,
                    row.tessellate_ms
                );
            }
            println!(
                "  whole process   {:8.1} ms (sum of stages, incl. gpu init)",
                row.process_ms
            );
            if let Some(m) = row.process_measured_ms {
                println!(
                    "  `inkshade render` {:6.1} ms (a separate process, start to exit, median of \
                     {}; the renderer starts while the model loads)",
                    m, args.process_runs
                );
            }
        }
        rows.push(row);
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    }
    if args.markdown {
        print!(
            "{}",
            markdown(args, &gpu::adapter_summary(&renderer), &rows)
        );
    }
    Ok(())
}

/// The rows as a section of `docs/performance.md`: a dated heading, the adapter, the command
/// that made it, and one table.
fn markdown(args: &BenchArgs, adapter: &str, rows: &[Row]) -> String {
    use std::fmt::Write as _;
    let command: Vec<String> = std::env::args()
        .skip(1)
        .map(|a| {
            if a.is_empty() || a.contains(|c: char| c.is_whitespace() || "'\"$`\\*?".contains(c)) {
                format!("'{}'", a.replace('\'', r"'\''"))
            } else {
                a
            }
        })
        .collect();
    let (w, h) = args.size;
    let mut out = String::new();
    let _ = writeln!(out, "## {}: `inkshade bench`\n", utc_now());
    let _ = writeln!(
        out,
        "Adapter: {adapter}. {w}x{h}, the median of {} steady frames.\n",
        args.frames
    );
    let _ = writeln!(out, "```sh\ninkshade {}\n```\n", command.join(" "));
    let lines = args.lines;
    let _ = write!(
        out,
        "| model | triangles | load | topology | upload | first frame | steady frame | cull | triangles sent |"
    );
    if lines {
        out.push_str(" extract | chain | tessellate |");
    }
    out.push_str(" `inkshade render` |\n|");
    let columns = 10 + if lines { 3 } else { 0 };
    out.push_str(&" --- |".repeat(columns));
    out.push('\n');
    for r in rows {
        let _ = write!(
            out,
            "| {} | {} | {:.1} ms | {:.1} ms | {:.1} ms | {:.1} ms | {:.1} ms | {:.1} ms | {} |",
            r.model,
            r.triangles,
            r.load_ms,
            r.topology_ms,
            r.upload_ms,
            r.first_frame_ms,
            r.steady_frame_ms,
            r.steady_cull_ms,
            r.triangles_sent
        );
        if lines {
            let _ = write!(
                out,
                " {:.2} ms | {:.2} ms | {:.2} ms |",
                r.extract_ms, r.chain_ms, r.tessellate_ms
            );
        }
        match r.process_measured_ms {
            Some(m) => {
                let _ = writeln!(out, " {m:.0} ms |");
            }
            None => out.push_str(" not run |\n"),
        }
    }
    out
}

/// The current time as `YYYY-MM-DD HH:MM UTC`, from the system clock.
fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (days, rest) = (secs / 86_400, secs % 86_400);
    let (y, m, d) = civil_from_days(days as i64);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02} UTC",
        rest / 3600,
        rest % 3600 / 60
    )
}

/// The proleptic Gregorian date of `days` since 1970-01-01 (Howard Hinnant's algorithm:
/// eras of 400 years, each 146,097 days, with March as the first month of a year).
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

#[cfg(test)]
mod tests {
    use super::civil_from_days;

    #[test]
    fn civil_dates_of_known_days() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(civil_from_days(20_805), (2026, 12, 18));
        assert_eq!(civil_from_days(-1), (1969, 12, 31));
    }
}
