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
    // The README's command as it is (default size: line widths are pixels at 1024 high).
    let o = run(&["render", "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (w, h, px) = read_png(&out);
    assert_eq!((w, h), (1024, 1024));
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
        "--no-lines",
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
        "--yaw",
        "0",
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
        "--fit",
        "spin",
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
        "--yaw",
        "0",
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
        "--fit",
        "spin",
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
        // Widths in absolute pixels: at 128 high, reference units would make hairlines.
        "--line-units",
        "px",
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
    for extra in [&["--aa", "analytic", "--lines"][..], &["--no-lines"][..]] {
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
                // The cylinder fit keeps the eye outside the bounding sphere, where culling is
                // exact; the tighter outline fit can bring it inside for the knot.
                "--fit",
                "spin",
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
fn flags_without_effect_say_so_once() {
    // SVG output needs no GPU: the checks that apply to it run everywhere.
    let svg = tmp("moot.svg");
    let svg = svg.to_str().unwrap();
    let cases_svg: &[(&[&str], &str)] = &[
        (&["--no-lines"], "--no-lines has no effect on SVG output"),
        (
            &["--shininess", "8"],
            "--shininess has no effect in toon shading",
        ),
        (
            &["--shading", "phong", "--diffuse-threshold", "0.2"],
            "--diffuse-threshold has no effect in Phong shading",
        ),
        (
            &["--ortho", "--fov", "20"],
            "--fov has no effect with --ortho",
        ),
        (
            &["--ortho", "--distance", "5"],
            "--distance has no effect on an orthographic",
        ),
        (
            &["--target", "0,0,0", "--distance", "5", "--margin", "0.2"],
            "--margin has no effect with both --target and --distance",
        ),
        (
            &["--facing-hysteresis", "3"],
            "--facing-hysteresis has no effect on a single image",
        ),
        (
            &["--no-specular", "--specular", "blinn"],
            "--specular has no effect without a highlight",
        ),
    ];
    for (flags, want) in cases_svg {
        let mut args = vec!["render", "cube", "--size", "32x32", "-o", svg];
        args.extend_from_slice(flags);
        let o = run(&args);
        assert!(o.status.success(), "{flags:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert_eq!(err.matches(want).count(), 1, "{flags:?}: {err}");
        assert!(
            err.contains(&format!("warning: {want}")),
            "{flags:?}: {err}"
        );
    }
    // A plain render warns about nothing.
    let o = run(&["render", "cube", "--size", "32x32", "-o", svg]);
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));

    if !gpu_available() {
        return;
    }
    let png = tmp("moot.png");
    let png = png.to_str().unwrap();
    let cases_png: &[(&[&str], &str)] = &[
        (
            &["--no-lines", "--line-types", "crease", "--taper", "2"],
            "--line-types has no effect with --no-lines",
        ),
        (
            &["--no-lines", "--taper", "2"],
            "--taper has no effect with --no-lines",
        ),
        (
            &["--hidden-lines", "dashed"],
            "--hidden-lines has no effect on PNG output",
        ),
        (
            &["--svg-fill", "bands"],
            "--svg-fill has no effect on PNG output",
        ),
        (
            &["--svg-plotter"],
            "--svg-plotter has no effect on PNG output",
        ),
    ];
    for (flags, want) in cases_png {
        let mut args = vec!["render", "cube", "--size", "8x8", "-o", png];
        args.extend_from_slice(flags);
        let o = run(&args);
        assert!(o.status.success(), "{flags:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert_eq!(err.matches(want).count(), 1, "{flags:?}: {err}");
    }
    // Batches and turntables warn once, not once per model or frame.
    let dir = tmp("moot-batch/");
    let o = run(&[
        "render",
        "cube",
        "sphere:8",
        "--size",
        "8x8",
        "--shininess",
        "4",
        "-o",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        stderr(&o).matches("--shininess has no effect").count(),
        1,
        "{}",
        stderr(&o)
    );
    let gif = tmp("moot.gif");
    let o = run(&[
        "turntable",
        "cube",
        "--frames",
        "2",
        "--size",
        "8x8",
        "-q",
        "--svg-plotter",
        "-o",
        gif.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        stderr(&o)
            .matches("--svg-plotter has no effect on GIF and PNG output")
            .count(),
        1,
        "{}",
        stderr(&o)
    );
}

/// Connected groups (4-neighbours) of pixels where `keep` holds, as their sizes.
fn components(w: usize, h: usize, keep: impl Fn(usize) -> bool) -> Vec<usize> {
    let mut seen = vec![false; w * h];
    let mut sizes = Vec::new();
    for start in 0..w * h {
        if seen[start] || !keep(start) {
            continue;
        }
        seen[start] = true;
        let (mut stack, mut n) = (vec![start], 0);
        while let Some(i) = stack.pop() {
            n += 1;
            let (x, y) = (i % w, i / w);
            let mut push = |j: usize| {
                if !seen[j] && keep(j) {
                    seen[j] = true;
                    stack.push(j);
                }
            };
            if x > 0 {
                push(i - 1);
            }
            if x + 1 < w {
                push(i + 1);
            }
            if y > 0 {
                push(i - w);
            }
            if y + 1 < h {
                push(i + w);
            }
        }
        sizes.push(n);
    }
    sizes
}

/// Highlight components larger than 4 px in a toon render of `model` on a transparent
/// background (highlight: the near-white tone above the lit one).
fn highlight_blobs(model: &str, extra: &[&str]) -> usize {
    let out = tmp(&format!(
        "hl-{}.png",
        extra.join("_").replace(['-', '.'], "")
    ));
    let mut args = vec![
        "render",
        model,
        "--no-lines",
        "--size",
        "400x400",
        "--background",
        "transparent",
        "-q",
        "-o",
    ];
    let o_str = out.to_str().unwrap().to_owned();
    args.push(&o_str);
    args.extend_from_slice(extra);
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let (w, h, px) = read_png(&out);
    let hl = |i: usize| {
        let p = &px[i * 4..i * 4 + 4];
        p[3] == 255 && p[0] >= 250 && p[1] >= 250 && p[2] >= 250
    };
    components(w as usize, h as usize, hl)
        .into_iter()
        .filter(|&n| n > 4)
        .count()
}

#[test]
fn smoothed_shading_gives_the_bunny_a_few_coherent_highlights() {
    let Some(bunny) = inkshade_testkit::model("stanford-bunny.obj") else {
        eprintln!("SKIP: stanford-bunny.obj not found (set INKSHADE_MODELS)");
        return;
    };
    if !gpu_available() {
        return;
    }
    let bunny = bunny.to_str().unwrap();
    // N = 8: the bunny's smooth parts (back, haunch, head, ears, chest) each catch at most one
    // or two highlights from the default light; more means noise flecks are left.
    let smooth = highlight_blobs(bunny, &["--smooth-shading", "0.02", "--min-highlight", "6"]);
    let raw = highlight_blobs(bunny, &["--smooth-shading", "0", "--min-highlight", "0"]);
    assert!(
        smooth <= 8,
        "{smooth} highlight blobs with smoothing (raw: {raw})"
    );
    assert!(
        raw >= smooth + 5,
        "smoothing must matter: {raw} raw vs {smooth}"
    );
    // The paper's preset shades with the model's own normals, exactly as without smoothing.
    let a = tmp("paper-a.png");
    let b = tmp("paper-b.png");
    for (out, extra) in [(&a, &[][..]), (&b, &["--smooth-shading", "0"][..])] {
        let mut args = vec![
            "render", bunny, "--style", "paper", "--size", "200x200", "-q", "-o",
        ];
        args.push(out.to_str().unwrap());
        args.extend_from_slice(extra);
        let o = run(&args);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(read_png(&a), read_png(&b));
}

#[test]
fn the_ink_preset_has_a_visible_black_shadow() {
    if !gpu_available() {
        return;
    }
    for name in ["teapot.obj", "stanford-bunny.obj"] {
        let Some(path) = inkshade_testkit::model(name) else {
            eprintln!("SKIP: {name} not found (set INKSHADE_MODELS)");
            continue;
        };
        let out = tmp(&format!("ink-{name}.png"));
        let o = run(&[
            "render",
            path.to_str().unwrap(),
            "--style",
            "ink",
            "--no-lines",
            "--size",
            "200x200",
            "--background",
            "transparent",
            "-q",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let (_, _, px) = read_png(&out);
        let model: Vec<&[u8]> = px.chunks_exact(4).filter(|p| p[3] == 255).collect();
        let black = model.iter().filter(|p| p[0] < 30).count();
        let share = black as f64 / model.len() as f64;
        // A visible shadow: a sizeable black region, not a rim of a few pixels.
        assert!(
            share > 0.15 && share < 0.85,
            "{name}: {:.0}% black",
            share * 100.0
        );
    }
}

#[test]
fn an_obj_with_uvs_finds_its_texture_or_says_how() {
    let dir = tmp("texdisc");
    std::fs::create_dir_all(&dir).unwrap();
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n";
    let model = dir.join("cow.obj");
    std::fs::write(&model, obj).unwrap();
    // No image beside it: a hint naming --texture.
    let o = run(&["info", model.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("--texture"), "{}", stderr(&o));
    // An image named like `*texture*` beside it: used, and said.
    let mut png = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png, 2, 2);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.write_header()
            .unwrap()
            .write_image_data(&[200; 16])
            .unwrap();
    }
    std::fs::write(dir.join("cow_texture.png"), &png).unwrap();
    let o = run(&["info", model.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("using") && e.contains("cow_texture.png"), "{e}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["textured_materials"], 1, "{v}");
}

#[test]
fn info_prints_the_up_axis_and_why() {
    let dir = tmp("upinfo");
    std::fs::create_dir_all(&dir).unwrap();
    let stl = dir.join("part.stl");
    std::fs::write(
        &stl,
        "solid p\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n\
         endloop\nendfacet\nendsolid p\n",
    )
    .unwrap();
    let o = run(&["info", stl.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("up axis (auto):     z (STL"), "{out}");
    let o = run(&["info", "knot"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("up axis (auto):     y (built-in"), "{out}");
}

#[test]
fn without_o_the_picture_is_named_after_the_model() {
    if !gpu_available() {
        return;
    }
    let dir = tmp("naming");
    std::fs::create_dir_all(&dir).unwrap();
    let o = bin()
        .current_dir(&dir)
        .args(["render", "sphere:12", "--size", "8x8", "-q"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("sphere_12.png").is_file());
    // A batch into the current folder: names differing only in case do not collide.
    let a = dir.join("a");
    let b = dir.join("b");
    std::fs::create_dir_all(&a).unwrap();
    std::fs::create_dir_all(&b).unwrap();
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    std::fs::write(a.join("Part.obj"), tri).unwrap();
    std::fs::write(b.join("part.obj"), tri).unwrap();
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let o = bin()
        .current_dir(&out)
        .args(["render", "../a/Part.obj", "../b/part.obj", "--size", "8x8"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["Part.png", "part_obj.png"], "{}", stderr(&o));
    assert!(
        stderr(&o).contains("../b/part.obj -> part_obj.png"),
        "{}",
        stderr(&o)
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
