//! End-to-end tests of the `inkshade` command line: the README's first command, bad input,
//! compare figures, turntables, batches, presets and SVG output.

mod common;

use common::{bin, gpu_available, read_png, run, stderr, tmp};
use std::process::Output;

#[test]
fn readme_first_command_renders_a_builtin() {
    if !gpu_available() {
        return;
    }
    let out = tmp("knot.png");
    let o = run(&[
        "render",
        "--lines",
        "--size",
        "160x120",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (w, h, px) = read_png(&out);
    assert_eq!((w, h), (160, 120));
    // Something was drawn: not every pixel is the white background, and some are near black
    // (the ink lines).
    let dark = px.chunks_exact(4).filter(|p| p[0] < 60).count();
    let white = px.chunks_exact(4).filter(|p| p[0] == 255).count();
    assert!(dark > 30, "only {dark} dark pixels");
    assert!(white > 1000 && white < px.len() / 4, "{white} white pixels");
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let bad = tmp("broken.ply");
    std::fs::write(&bad, b"ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\nend_header\n\x01\x02").unwrap();
    let o = run(&["info", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("broken.ply"), "{e}");
    let o = run(&["info", "no/such/file.obj"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("no/such/file.obj"));
    // Bad flag values are refused before any work, with what was wrong.
    for (args, needle) in [
        (&["render", "--diffuse-threshold", "1.5"][..], "1.5"),
        (&["render", "--diffuse-threshold", "NaN"][..], "NaN"),
        (&["render", "--size", "0x10"][..], "out of range"),
        (&["render", "--style", "nosuchpreset"][..], "nosuchpreset"),
        (&["render", "--light", "0,0,0"][..], "zero"),
        (&["render", "-o", "x.bmp"][..], ".bmp"),
    ] {
        let o = run(args);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert_ne!(o.status.code(), Some(101), "{args:?} panicked");
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
    }
}

/// Runs `args` and waits at most `limit` for the exit; a run still going then is killed and
/// reported as `None`.
fn run_with_limit(args: &[&str], limit: std::time::Duration) -> Option<Output> {
    let mut child = bin()
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run inkshade");
    let start = std::time::Instant::now();
    while start.elapsed() < limit {
        if child.try_wait().expect("wait for inkshade").is_some() {
            return Some(child.wait_with_output().expect("collect output"));
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
    None
}

#[test]
fn an_error_while_the_gpu_starts_exits_cleanly() {
    // The renderer starts on a thread while the model loads. An error found meanwhile used to
    // end the process while the driver was still starting: Mesa then hung in its exit
    // handlers, or aborted, or segfaulted, after printing the error (on lavapipe, in about a
    // third of runs whose error came 40-120 ms after the start). Models of growing size whose
    // last line is broken put the error at different moments of the start; each run must
    // exit with code 1, promptly, and name the file and line.
    let out = tmp("never-written.png");
    for n in [50_000usize, 100_000, 150_000, 200_000, 300_000] {
        let mut obj = String::with_capacity(n * 24);
        for i in 0..n {
            let t = i as f32 * 0.001;
            obj.push_str(&format!("v {} {} {}\n", t.cos(), t.sin(), t * 0.01));
        }
        obj.push_str("f 1 2 3\nf 1 2 not-a-number\n");
        let model = tmp(&format!("late-error-{n}.obj"));
        std::fs::write(&model, obj).unwrap();
        for cmd in ["render", "compare", "turntable", "render"] {
            let args = [cmd, model.to_str().unwrap(), "-o", out.to_str().unwrap()];
            let o = run_with_limit(&args, std::time::Duration::from_secs(60))
                .unwrap_or_else(|| panic!("{args:?} did not exit within 60 s"));
            assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
            let e = stderr(&o);
            assert!(e.contains(&format!("late-error-{n}.obj:{}:", n + 2)), "{e}");
            assert!(!out.exists(), "{args:?} wrote an output");
        }
    }
}

#[test]
fn no_renderer_says_what_to_install() {
    // Vulkan with no driver manifest to load: no adapter at all. Every command that renders
    // fails with code 1 and says how to get a renderer (the CLI's hint, not the library's).
    let out = tmp("no-adapter.png");
    let gif = tmp("no-adapter.gif");
    let dir = format!("{}/", tmp("no-adapter-batch").display());
    let (out, gif) = (out.to_str().unwrap(), gif.to_str().unwrap());
    for args in [
        &["render", "cube", "-o", out][..],
        &["render", "cube", "cube:2", "-o", &dir][..],
        &["compare", "cube", "-o", out][..],
        &["turntable", "cube", "--frames", "2", "-o", gif][..],
        &["bench", "cube", "--frames", "1", "--process-runs", "0"][..],
    ] {
        let o = bin()
            .args(args)
            .args(["--backend", "vulkan"])
            .env("VK_ICD_FILENAMES", "/nonexistent/inkshade-test-icd.json")
            .env("VK_DRIVER_FILES", "/nonexistent/inkshade-test-icd.json")
            .output()
            .expect("run inkshade");
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {e}");
        assert!(
            e.contains("apt-get install -y mesa-vulkan-drivers libvulkan1"),
            "{args:?}: {e}"
        );
        assert!(e.contains("--backend gl"), "{args:?}: {e}");
    }
    assert!(!std::path::Path::new(&dir).join("cube.png").exists());
}

#[test]
fn texture_warnings_and_errors_name_the_files() {
    // SVG output needs no GPU; the texture is still read and applied.
    let png = tmp("red.png");
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, 1, 1);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().unwrap();
        w.write_image_data(&[255, 0, 0, 255]).unwrap();
    }
    std::fs::write(&png, bytes).unwrap();
    let svg = tmp("textured.svg");
    let (png, svg) = (png.to_str().unwrap(), svg.to_str().unwrap());
    let o = run(&["render", "cube", "--texture", png, "-o", svg]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(
            "warning: cube: the model has no texture coordinates, so --texture has no effect"
        ),
        "{}",
        stderr(&o)
    );
    let o = run(&[
        "render",
        "cube",
        "--texture",
        "no/such/texture.png",
        "-o",
        svg,
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("no/such/texture.png: "),
        "{}",
        stderr(&o)
    );
}

#[test]
fn info_json_of_unwelded_cube() {
    let o = run(&["info", "cube-unwelded", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["vertices"], 24);
    assert_eq!(v["welded_vertices"], 8);
    assert_eq!(v["edges"], 18);
    assert_eq!(v["boundary_edges"], 0);
    assert_eq!(v["components"], 1);
}

#[test]
fn info_counts_match_the_models_readme() {
    // The last column: whether back faces are culled (closed), culled with the holes redrawn
    // (5 holes in the bunny's base, the teapot's open seams), or never.
    let cases = [
        ("stanford-bunny.obj", 69451, 34834, "except behind holes"),
        ("teapot.obj", 6320, 3241, "except behind holes"),
        ("featuretype.STL", 3476, 1722, "always"),
        (
            "suzanne-gltf/Suzanne.gltf",
            3936,
            2012,
            "except behind holes",
        ),
        ("Duck.glb", 4212, 2108, "always"),
    ];
    for (file, tris, welded, culling) in cases {
        let Some(p) = inkshade_testkit::model(file) else {
            continue;
        };
        let o = run(&["info", p.to_str().unwrap(), "--json"]);
        assert!(o.status.success(), "{file}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["triangles"], tris, "{file}");
        assert_eq!(v["welded_vertices"], welded, "{file}");
        assert_eq!(v["back_face_culling"], culling, "{file}: {v}");
    }
}

#[test]
fn compare_panel_b_equals_a_toon_render() {
    if !gpu_available() {
        return;
    }
    let fig = tmp("fig.png");
    let o = run(&[
        "compare",
        "--size",
        "96x80",
        "-q",
        "-o",
        fig.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (w, h, px) = read_png(&fig);
    assert_eq!(w, 3 * 96);
    assert!(h > 80, "captions below the panels");
    let toon = tmp("toon.png");
    let o = run(&[
        "render",
        "sphere",
        "--shading",
        "toon",
        "--size",
        "96x80",
        "-q",
        "-o",
        toon.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, _, t) = read_png(&toon);
    for y in 0..80usize {
        let row = &px[(y * w as usize + 96) * 4..(y * w as usize + 192) * 4];
        assert_eq!(row, &t[y * 96 * 4..(y + 1) * 96 * 4], "row {y} differs");
    }
    // Panel order: (a) is Phong, which differs from the toon panel.
    let a = &px[(40 * w as usize) * 4..(40 * w as usize + 96) * 4];
    assert_ne!(a, &t[40 * 96 * 4..41 * 96 * 4]);
}

#[test]
fn turntable_gif_has_n_frames_and_frame_k_is_render_at_yaw() {
    if !gpu_available() {
        return;
    }
    let gif_path = tmp("spin.gif");
    let o = run(&[
        "turntable",
        "cube",
        "--frames",
        "6",
        "--size",
        "48x48",
        "-q",
        "-o",
        gif_path.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts
        .read_info(std::fs::File::open(&gif_path).unwrap())
        .unwrap();
    let mut n = 0;
    while dec.read_next_frame().unwrap().is_some() {
        n += 1;
    }
    assert_eq!(n, 6);

    // Frames in a folder are lossless: frame 2 of 6 equals a render at yaw 120.
    let dir = tmp("frames/");
    let o = run(&[
        "turntable",
        "cube",
        "--frames",
        "2..3",
        "--total",
        "6",
        "--size",
        "48x48",
        "-q",
        "-o",
        &format!("{}/", dir.display()),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let frame = dir.join("frame_0002.png");
    let single = tmp("yaw120.png");
    let o = run(&[
        "render",
        "cube",
        "--yaw",
        "120",
        "--size",
        "48x48",
        "-q",
        "-o",
        single.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(read_png(&frame), read_png(&single));
    assert!(
        !dir.join("frame_0001.png").exists(),
        "only the slice is rendered"
    );
}

#[test]
fn batch_reports_the_broken_file_and_renders_the_rest() {
    if !gpu_available() {
        return;
    }
    let good = tmp("good.obj");
    std::fs::write(
        &good,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
    )
    .unwrap();
    let broken = tmp("broken.stl");
    std::fs::write(
        &broken,
        b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 nope\n",
    )
    .unwrap();
    let out = tmp("batch/");
    let o = run(&[
        "render",
        good.to_str().unwrap(),
        broken.to_str().unwrap(),
        "torus",
        "--size",
        "32x32",
        "-q",
        "-o",
        &format!("{}/", out.display()),
    ]);
    assert!(!o.status.success(), "a failed model must fail the batch");
    assert_ne!(o.status.code(), Some(101));
    assert!(stderr(&o).contains("broken.stl"), "{}", stderr(&o));
    assert!(out.join("good.png").exists());
    assert!(out.join("torus.png").exists());
    assert!(!out.join("broken.png").exists());
}

#[test]
fn every_preset_parses_and_renders() {
    let o = run(&["styles"]);
    assert!(o.status.success());
    let list = String::from_utf8_lossy(&o.stdout).into_owned();
    let names: Vec<&str> = list
        .lines()
        .take_while(|l| !l.is_empty())
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert!(names.len() >= 6, "{list}");
    let gpu = gpu_available();
    for name in names {
        let o = run(&["styles", "show", name]);
        assert!(o.status.success(), "{name}");
        let file = tmp(&format!("{name}.toml"));
        std::fs::write(&file, &o.stdout).unwrap();
        if gpu {
            let out = tmp(&format!("{name}.png"));
            let o = run(&[
                "render",
                "knot",
                "--style",
                file.to_str().unwrap(),
                "--size",
                "48x48",
                "-q",
                "-o",
                out.to_str().unwrap(),
            ]);
            assert!(o.status.success(), "{name}: {}", stderr(&o));
            assert!(out.exists());
        }
    }
}

#[test]
fn svg_output_is_well_formed() {
    if !gpu_available() {
        return;
    }
    for extra in [
        &[][..],
        &["--svg-fill", "bands"][..],
        &["--svg-plotter"][..],
    ] {
        let out = tmp("sphere.svg");
        let mut args = vec![
            "render",
            "torus",
            "--size",
            "200x150",
            "-q",
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = run(&args);
        assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
        let text = std::fs::read_to_string(&out).unwrap();
        assert!(text.contains("viewBox=\"0 0 200 150\""), "{extra:?}");
        let mut reader = quick_xml::Reader::from_str(&text);
        let mut paths = 0;
        loop {
            match reader.read_event() {
                Ok(quick_xml::events::Event::Eof) => break,
                Ok(quick_xml::events::Event::Start(e) | quick_xml::events::Event::Empty(e))
                    if e.name().as_ref() == b"path" =>
                {
                    paths += 1
                }
                Ok(_) => {}
                Err(e) => panic!("{extra:?}: invalid XML: {e}"),
            }
        }
        assert!(paths > 0, "{extra:?}: no paths");
    }
}

#[test]
fn a_large_batch_finishes() {
    // Many models with lines: loaders fill the rayon pool while the renderer's own parallel work
    // needs it. This once deadlocked; a regression fails here after a minute instead of hanging.
    if !gpu_available() {
        return;
    }
    let out = tmp("big-batch/");
    let specs: Vec<String> = (0..12).map(|i| format!("sphere:{}", 8 + i)).collect();
    let mut child = bin()
        .arg("render")
        .args(&specs)
        .args(["--lines", "--size", "24x24", "-q", "-o"])
        .arg(format!("{}/", out.display()))
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > std::time::Duration::from_secs(60) {
            let _ = child.kill();
            panic!("the batch did not finish within a minute (deadlock?)");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    assert!(status.success());
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 12);
}

/// SVG frames in a folder: one well-formed SVG per frame of the slice, equal to `render
/// --yaw` of the same angle as SVG.
#[test]
fn turntable_writes_svg_frames() {
    let dir = tmp("svgframes/");
    let o = run(&[
        "turntable",
        "torus",
        "--frames",
        "1..3",
        "--total",
        "8",
        "--format",
        "svg",
        "--size",
        "64x64",
        "-q",
        "-o",
        &format!("{}/", dir.display()),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for k in 1..3 {
        let text = std::fs::read_to_string(dir.join(format!("frame_{k:04}.svg"))).unwrap();
        let tree = resvg::usvg::Tree::from_str(&text, &resvg::usvg::Options::default());
        assert!(tree.is_ok(), "frame {k} is valid SVG");
        assert!(text.contains("<path"), "frame {k} has lines");
    }
    assert!(!dir.join("frame_0000.svg").exists());
    let single = tmp("torus45.svg");
    let o = run(&[
        "render",
        "torus",
        "--yaw",
        "45",
        "--size",
        "64x64",
        "-q",
        "-o",
        single.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(single).unwrap(),
        std::fs::read_to_string(dir.join("frame_0001.svg")).unwrap()
    );
    // SVG frames need a folder.
    let o = run(&["turntable", "torus", "--format", "svg", "-o", "x.gif"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("folder"), "{}", stderr(&o));
}

/// With facing hysteresis a frame depends on the frames before it: a slice replays their
/// line extraction, so its frames equal the same frames of a full run (and differ from frames
/// rendered without hysteresis, or the check would prove nothing).
#[test]
fn turntable_slice_with_hysteresis_matches_the_full_run() {
    let frames = |name: &str, spec: &str, extra: &[&str]| {
        let dir = tmp(name);
        let out = format!("{}/", dir.display());
        let mut args = vec![
            "turntable",
            "knot",
            "--frames",
            spec,
            "--total",
            "120",
            "--format",
            "svg",
            "--size",
            "96x96",
            "-q",
            "-o",
            &out,
        ];
        args.extend_from_slice(extra);
        let o = run(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        move |k: u32| std::fs::read_to_string(dir.join(format!("frame_{k:04}.svg"))).unwrap()
    };
    let full = frames("hyst-full/", "0..6", &["--facing-hysteresis", "10"]);
    let slice = frames("hyst-slice/", "4..6", &["--facing-hysteresis", "10"]);
    let plain = frames("hyst-plain/", "4..6", &[]);
    let mut differs = false;
    for k in 4..6 {
        assert_eq!(
            slice(k),
            full(k),
            "frame {k} of the slice equals the full run"
        );
        differs |= plain(k) != full(k);
    }
    assert!(differs, "10 degrees of hysteresis changed no frame");
    assert_eq!(
        full(0),
        plain_first("knot"),
        "the first frame is plain Eq. 6"
    );
}

/// Frame 0 of a plain SVG turntable of `model` (120 frames).
fn plain_first(model: &str) -> String {
    let dir = tmp("hyst-first/");
    let out = format!("{}/", dir.display());
    let o = run(&[
        "turntable",
        model,
        "--frames",
        "0..1",
        "--total",
        "120",
        "--format",
        "svg",
        "--size",
        "96x96",
        "-q",
        "-o",
        &out,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::read_to_string(dir.join("frame_0000.svg")).unwrap()
}

/// `--stability` on a turning sphere: its outline hardly changes and nothing flickers; the
/// CSV has one row per frame pair.
#[test]
fn turntable_stability_of_a_sphere() {
    if !gpu_available() {
        return;
    }
    let csv = tmp("stability.csv");
    let o = run(&[
        "turntable",
        "sphere",
        "--frames",
        "12",
        "--size",
        "128x128",
        "--stability",
        "--stability-csv",
        csv.to_str().unwrap(),
        "-q",
        "-o",
        tmp("sphere.gif").to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("stability over 11 frame pairs"), "{err}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), 11);
    for row in rows {
        let f: Vec<f64> = row.split(',').map(|x| x.parse().unwrap()).collect();
        let (pixels, changed_share, flicker) = (f[1], f[5], f[3]);
        assert!(pixels > 300.0, "the outline is measured: {row}");
        assert!(
            changed_share < 0.2,
            "a sphere's outline barely changes: {row}"
        );
        assert_eq!(flicker, 0.0, "{row}");
    }
}

#[test]
fn gl_frames_with_lines_say_they_have_no_msaa() {
    // The GL backend cannot read a multisampled depth buffer in the stroke pass, so frames with
    // lines are single-sampled there: the user is told, and `--timings` shows it.
    let out = tmp("gl-lines.png");
    let o = run(&[
        "render",
        "--backend",
        "gl",
        "--lines",
        "--size",
        "64x64",
        "--timings",
        "-o",
        out.to_str().unwrap(),
    ]);
    if !o.status.success() {
        eprintln!("SKIP: no GL adapter: {}", stderr(&o));
        return;
    }
    let e = stderr(&o);
    assert!(
        e.contains("render:") && e.contains("1 sample per pixel"),
        "{e}"
    );
    assert!(
        e.contains("note: the GL backend draws frames with lines without MSAA"),
        "{e}"
    );
    // Without lines, or with MSAA not asked for, there is nothing to say.
    for extra in [&["--aa", "analytic", "--lines"][..], &[][..]] {
        let o = bin()
            .args(["render", "--backend", "gl", "--size", "64x64", "-o"])
            .arg(&out)
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(!stderr(&o).contains("note:"), "{extra:?}: {}", stderr(&o));
    }
}

#[test]
fn closed_models_are_culled_as_the_cli_frames_them() {
    // The CLI frames a model on its tight bounding sphere, so the near plane cuts the box's own
    // sphere: culling must still be found safe for a closed model, and never used for an open one.
    if !gpu_available() {
        eprintln!("SKIP: no GPU adapter");
        return;
    }
    let out = tmp("cull.png");
    let open = tmp("cull-open.obj");
    std::fs::write(
        &open,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0.2\nf 1 2 3\nf 2 4 3\n",
    )
    .unwrap();
    for (model, culled) in [
        ("sphere", true),
        ("knot", true),
        (open.to_str().unwrap(), false),
    ] {
        for yaw in ["0", "45"] {
            let o = run(&[
                "render",
                model,
                "--yaw",
                yaw,
                "--size",
                "64",
                "--timings",
                "-o",
                out.to_str().unwrap(),
            ]);
            assert!(o.status.success(), "{}", stderr(&o));
            let e = stderr(&o);
            assert_eq!(
                e.contains("back faces culled"),
                culled,
                "{model} yaw {yaw}: {e}"
            );
        }
    }
}

#[test]
fn bench_json_reports_stages_and_culling() {
    if !gpu_available() {
        eprintln!("SKIP: no GPU adapter");
        return;
    }
    let o = run(&[
        "bench",
        "sphere",
        "--size",
        "128",
        "--frames",
        "2",
        "--process-runs",
        "0",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    let row = v
        .as_array()
        .and_then(|a| a.first())
        .or_else(|| v["models"].as_array().and_then(|a| a.first()))
        .cloned()
        .unwrap_or_else(|| panic!("no model row in {v}"));
    let tris = row["triangles"].as_u64().expect("triangles");
    let sent = row["triangles_sent"].as_u64().expect("triangles_sent");
    // The closed sphere is culled, and clusters facing away are not sent at all.
    assert_eq!(row["culled"], true, "{row}");
    assert!(sent > 0 && sent < tris, "{sent} of {tris}");
    assert!(
        row["steady_frame_ms"].as_f64().is_some_and(|t| t > 0.0),
        "{row}"
    );
}

#[test]
fn line_types_name_the_valid_ones_and_curves_reach_the_svg() {
    let o = run(&["render", "--lines", "--line-types", "contour,sugestive"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("sugestive") && e.contains("suggestive, ridge, valley, intersection"),
        "{e}"
    );
    // Contours and ridges in an SVG (no GPU needed): every curve type gets through visibility
    // and the writer.
    let out = tmp("contour.svg");
    let o = run(&[
        "render",
        "torus",
        "--lines",
        "--line-types",
        "contour,ridge,suggestive",
        "--pitch",
        "30",
        "--size",
        "200x150",
        "-q",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.matches("<path").count() > 0, "no paths");
    // `info` prints the curvature: a unit sphere has κ close to 1 everywhere.
    let o = run(&["info", "sphere:48", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (lo, hi) = (
        v["curvature_min"].as_f64().unwrap(),
        v["curvature_max"].as_f64().unwrap(),
    );
    assert!(lo > 0.8 && hi < 1.2, "κ from {lo} to {hi}");
    assert!(v["curvature_ms"].as_f64().unwrap() >= 0.0);
}
