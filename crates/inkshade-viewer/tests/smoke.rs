//! Smoke test of the viewer under Xvfb: open the window, render a few spinning frames, save a
//! screenshot and exit; the same with one render worker, presenting through the wgpu surface,
//! gives the same picture (the default presents through softbuffer on a software rasterizer);
//! a window too small for the view still ends; and a broken model must end smoke mode with an
//! error, never a panic.
//!
//! winit needs the main thread, so this test has its own `main` (`harness = false`) and re-runs
//! its own binary under `xvfb-run`, with `INKSHADE_SMOKE_CHILD` telling the child what to do.
//! Without `xvfb-run` on PATH it prints `SKIP` and passes.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

use inkshade_viewer::{Present, ViewerOptions, run};

const CHILD: &str = "INKSHADE_SMOKE_CHILD";
const SHOT: (u32, u32) = (320, 240);

/// In the child: `SHOT_PATH|MODEL[|RENDERERS[|PRESENT[|WxH]]]` runs smoke mode on MODEL;
/// PRESENT is `surface` or `software` (anything else: the default), WxH the window size.
fn child(spec: &str) -> ExitCode {
    let mut parts = spec.split('|');
    let (Some(shot), Some(model)) = (parts.next(), parts.next()) else {
        eprintln!("bad {CHILD} value `{spec}`");
        return ExitCode::FAILURE;
    };
    let renderers = parts.next().and_then(|n| n.parse().ok());
    let present = match parts.next() {
        Some("surface") => Present::Surface,
        Some("software") => Present::Software,
        _ => Present::Auto,
    };
    let size = parts
        .next()
        .and_then(|s| s.split_once('x'))
        .and_then(|(w, h)| Some((w.parse().ok()?, h.parse().ok()?)))
        .unwrap_or((640, 480));
    let opts = ViewerOptions {
        renderers,
        present,
        model: model.to_owned(),
        frames: Some(6),
        spin: true,
        stats: true,
        screenshot: Some(PathBuf::from(shot)),
        screenshot_size: Some(SHOT),
        size,
        ..ViewerOptions::default()
    };
    match run(opts) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("viewer error: {e}");
            ExitCode::from(3)
        }
    }
}

/// What the stats must say with the default options, about render workers (two on a
/// software rasterizer, lavapipe or llvmpipe, one on a GPU) and about presenting (softbuffer
/// on a software rasterizer); `None` when no adapter opens here.
fn expected_stats() -> Option<[&'static str; 2]> {
    let r = inkshade_gpu::Renderer::new(&inkshade_gpu::GpuOptions::default()).ok()?;
    Some(if r.raster_tuning().render_workers == 2 {
        [" on 2 workers,", "presented by softbuffer"]
    } else {
        [" on 1 worker,", "window: "]
    })
}

fn on_path(exe: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(exe).is_file()))
}

/// Runs the child under xvfb-run, killing it after `limit`.
fn run_child(spec: &str, dir: &Path, limit: Duration) -> (Option<i32>, String) {
    let exe = std::env::current_exe().expect("own path");
    let runtime = dir.join("xdg");
    std::fs::create_dir_all(&runtime).expect("runtime dir");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = std::fs::set_permissions(&runtime, std::fs::Permissions::from_mode(0o700));
    }
    let mut child = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(exe)
        .env(CHILD, spec)
        .env_remove("WAYLAND_DISPLAY")
        .env("XDG_RUNTIME_DIR", &runtime)
        .env("WGPU_VALIDATION", "0")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn xvfb-run");
    let mut stderr = child.stderr.take().expect("stderr");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut stderr, &mut s);
        s
    });
    let start = Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().expect("wait") {
            break Some(st);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let err = reader.join().unwrap_or_default();
    (status.and_then(|s| s.code()), err)
}

/// The RGBA pixels of a screenshot, which must be [`SHOT`] in size.
fn read_png(path: &Path) -> Result<Vec<[u8; 4]>, String> {
    let file = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .map_err(|e| e.to_string())?;
    let mut buf = vec![0; reader.output_buffer_size().ok_or("no buffer size")?];
    let info = reader.next_frame(&mut buf).map_err(|e| e.to_string())?;
    if (info.width, info.height) != SHOT {
        return Err(format!(
            "size {}x{}, want {SHOT:?}",
            info.width, info.height
        ));
    }
    Ok(buf[..info.buffer_size()]
        .chunks_exact(4)
        .map(|p| [p[0], p[1], p[2], p[3]])
        .collect())
}

fn check_png(path: &Path) -> Result<(), String> {
    let px = read_png(path)?;
    // The background is white; the model must cover a real part of the image, with more than
    // one tone (toon shading), and lines draw dark pixels.
    let background = px.iter().filter(|p| p[..3] == [255, 255, 255]).count();
    let covered = px.len() - background;
    if covered * 20 < px.len() {
        return Err(format!(
            "only {covered} of {} pixels show the model",
            px.len()
        ));
    }
    let mut tones: Vec<[u8; 4]> = px.clone();
    tones.sort_unstable();
    tones.dedup();
    if tones.len() < 3 {
        return Err(format!("only {} distinct colours", tones.len()));
    }
    Ok(())
}

fn main() -> ExitCode {
    if let Ok(spec) = std::env::var(CHILD) {
        return child(&spec);
    }
    if !on_path("xvfb-run") {
        eprintln!("SKIP: viewer smoke test: xvfb-run is not on PATH (apt-get install xvfb xauth)");
        return ExitCode::SUCCESS;
    }
    let dir = std::env::temp_dir().join(format!("inkshade-viewer-smoke-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mut failures = Vec::new();

    // 1. A built-in model: frames, then a screenshot that shows it.
    let shot = dir.join("knot.png");
    let (code, err) = run_child(
        &format!("{}|knot", shot.display()),
        &dir,
        Duration::from_secs(240),
    );
    if code != Some(0) {
        failures.push(format!("smoke run exited with {code:?}:\n{err}"));
    } else if let Err(e) = check_png(&shot) {
        failures.push(format!("screenshot {}: {e}\n{err}", shot.display()));
    } else if !err.contains("fps") {
        failures.push(format!("--stats printed nothing:\n{err}"));
    } else if let Some(want) = expected_stats()
        && let Some(missing) = want.iter().find(|w| !err.contains(**w))
    {
        failures.push(format!("expected `{missing}` in the stats:\n{err}"));
    } else {
        eprintln!("ok: smoke screenshot {} checks out", shot.display());
    }

    // 2. One render worker and the wgpu surface: the same frames, the same screenshot (the
    //    default uses two workers on a software rasterizer, which take frames in turn, and
    //    presents through softbuffer).
    let shot1 = dir.join("knot-one-worker.png");
    let (code, err1) = run_child(
        &format!("{}|knot|1|surface", shot1.display()),
        &dir,
        Duration::from_secs(240),
    );
    match (code, read_png(&shot), read_png(&shot1)) {
        (Some(0), Ok(a), Ok(b)) => {
            let worst = a
                .iter()
                .zip(&b)
                .flat_map(|(p, q)| p.iter().zip(q).map(|(x, y)| x.abs_diff(*y)))
                .max()
                .unwrap_or(0);
            if worst > 2 {
                failures.push(format!(
                    "one and two render workers differ by up to {worst} levels:\n{err1}"
                ));
            } else if err1.contains("softbuffer") {
                failures.push(format!("`surface` presented through softbuffer:\n{err1}"));
            } else {
                eprintln!(
                    "ok: one render worker on the wgpu surface gives the same screenshot \
                     (within {worst})"
                );
            }
        }
        (code, a, b) => failures.push(format!(
            "one render worker: exit {code:?}, screenshots {:?} / {:?}:\n{err1}",
            a.err(),
            b.err()
        )),
    }

    // 3. A window too small for the 3D view beside the panel: smoke mode still ends, with the
    //    screenshot, and says why the view is empty.
    let tiny = dir.join("tiny-window.png");
    let (code, err) = run_child(
        &format!("{}|knot|||64x64", tiny.display()),
        &dir,
        Duration::from_secs(240),
    );
    if code != Some(0) || !err.contains("no room for the 3D view") {
        failures.push(format!("a 64x64 window: exit {code:?}, stderr:\n{err}"));
    } else if let Err(e) = check_png(&tiny) {
        failures.push(format!(
            "a 64x64 window: screenshot {}: {e}",
            tiny.display()
        ));
    } else {
        eprintln!("ok: a window with no room for the view still ends smoke mode");
    }

    // 4. A broken file: a clean error naming it, no panic, no screenshot.
    let broken = dir.join("broken.obj");
    std::fs::write(&broken, "v 0 0 0\nf 1 2 9\nnot obj at all\n").expect("write fixture");
    let shot2 = dir.join("never.png");
    let (code, err) = run_child(
        &format!("{}|{}", shot2.display(), broken.display()),
        &dir,
        Duration::from_secs(240),
    );
    if code != Some(3) || !err.contains("broken.obj") || err.contains("panicked") || shot2.exists()
    {
        failures.push(format!("broken model: exit {code:?}, stderr:\n{err}"));
    } else {
        eprintln!("ok: a broken model ends smoke mode with an error naming it");
    }

    let _ = std::fs::remove_dir_all(&dir);
    if failures.is_empty() {
        eprintln!("viewer smoke test: 4 checks passed");
        ExitCode::SUCCESS
    } else {
        for f in &failures {
            eprintln!("FAILED: {f}");
        }
        ExitCode::FAILURE
    }
}
