//! Hostile and sloppy input through the command line: closed pipes, signals mid-write, special
//! files as models, styles and outputs, read-only outputs, extreme coordinates and light
//! vectors, names with terminal escapes, and files that would hang the loader or exhaust
//! memory (run under an address-space limit, so an allocation abort would show as a signal).
//! Every case must end in a clear error or a correct image, never a hang, a panic or a signal.

mod common;

use common::{bin, gpu_available, read_png, run, stderr, tmp};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A fresh folder for one test.
fn folder(name: &str) -> PathBuf {
    let dir = tmp(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Waits for `child` at most `limit`; kills it and fails the test when it is still running.
fn wait_within(mut child: Child, limit: Duration, what: &str) -> Output {
    let start = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            return child.wait_with_output().expect("output");
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let out = child.wait_with_output().expect("output");
            panic!(
                "{what}: still running after {limit:?} (a hang); stderr: {}",
                stderr(&out)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Runs inkshade with `args` and at most `limit`, stdout and stderr captured.
fn run_within(args: &[&str], limit: Duration) -> Output {
    let child = bin()
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    wait_within(child, limit, &args.join(" "))
}

/// The command with its address space limited to `bytes` (unix), so that memory exhaustion
/// is an allocation failure the program must turn into an error, not an abort.
fn limited(bytes: u64) -> Command {
    let mut c = bin();
    #[cfg(unix)]
    {
        use std::os::unix::process::CommandExt;
        // SAFETY: only setrlimit, which is async-signal-safe, runs between fork and exec.
        unsafe {
            c.pre_exec(move || {
                let lim = libc::rlimit {
                    rlim_cur: bytes as libc::rlim_t,
                    rlim_max: bytes as libc::rlim_t,
                };
                if libc::setrlimit(libc::RLIMIT_AS, &lim) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
    }
    c
}

/// Asserts that `o` is an ordinary error exit (status 1) whose message is not an abort.
fn assert_clean_error(o: &Output, what: &str) {
    let e = stderr(o);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{what}: status {:?}: {e}",
        o.status
    );
    assert!(
        !e.contains("panicked") && !e.contains("memory allocation"),
        "{what}: {e}"
    );
}

/// How many pixels of two same-sized images differ by more than 8 levels in some channel.
fn differing_pixels(a: &[u8], b: &[u8]) -> usize {
    assert_eq!(a.len(), b.len());
    a.chunks_exact(4)
        .zip(b.chunks_exact(4))
        .filter(|(p, q)| p.iter().zip(q.iter()).any(|(x, y)| x.abs_diff(*y) > 8))
        .count()
}

#[test]
fn printing_into_a_closed_pipe_exits_quietly() {
    for args in [
        &["info", "sphere"][..],
        &["styles"][..],
        &["--help"][..],
        &["styles", "show", "ink"][..],
    ] {
        let mut child = bin()
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Close the reading end before the program prints.
        drop(child.stdout.take());
        let out = wait_within(child, Duration::from_secs(60), "closed pipe");
        let e = stderr(&out);
        assert!(
            !e.contains("panicked") && !e.contains("Broken pipe"),
            "{args:?}: {e}"
        );
        #[cfg(unix)]
        {
            use std::os::unix::process::ExitStatusExt;
            // Either it finished before noticing, or SIGPIPE ended it, as with any Unix tool.
            assert!(
                out.status.success() || out.status.signal() == Some(libc::SIGPIPE),
                "{args:?}: {:?}",
                out.status
            );
        }
    }
}

#[cfg(unix)]
#[test]
fn fifos_and_devices_are_refused_as_models_and_styles() {
    let dir = folder("special");
    let fifo = dir.join("model.obj");
    let style_fifo = dir.join("style.toml");
    for f in [&fifo, &style_fifo] {
        let made = Command::new("mkfifo").arg(f).status();
        if !made.map(|s| s.success()).unwrap_or(false) {
            eprintln!("SKIP: mkfifo is not available");
            return;
        }
    }
    let limit = Duration::from_secs(30);
    let o = run_within(&["info", fifo.to_str().unwrap()], limit);
    assert_clean_error(&o, "FIFO model");
    assert!(stderr(&o).contains("regular file"), "{}", stderr(&o));
    let o = run_within(&["info", "/dev/zero"], limit);
    assert_clean_error(&o, "/dev/zero model");
    let out = dir.join("out.png");
    let o = run_within(
        &[
            "render",
            "cube",
            "--style",
            style_fifo.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ],
        limit,
    );
    assert_clean_error(&o, "FIFO style");
    assert!(stderr(&o).contains("regular file"), "{}", stderr(&o));
    let o = run_within(
        &[
            "render",
            "cube",
            "--style",
            "/dev/zero",
            "-o",
            out.to_str().unwrap(),
        ],
        limit,
    );
    assert_clean_error(&o, "/dev/zero style");
    // In a batch the FIFO fails alone, without blocking the others.
    if gpu_available() {
        let batch = dir.join("batch");
        let o = run_within(
            &[
                "render",
                "cube",
                fifo.to_str().unwrap(),
                "-q",
                "--size",
                "16x16",
                "-o",
                &format!("{}/", batch.display()),
            ],
            Duration::from_secs(120),
        );
        assert_clean_error(&o, "batch with a FIFO");
        assert!(batch.join("cube.png").exists(), "{}", stderr(&o));
    }
}

#[test]
fn a_style_that_is_not_a_style_file_is_not_quoted() {
    let dir = folder("style-secret");
    let secret = dir.join("shadow");
    std::fs::write(&secret, "root:$6$TOPSECRETHASH:19000:0:99999:7:::\n").unwrap();
    let out = dir.join("o.png");
    let o = run(&[
        "render",
        "cube",
        "--style",
        secret.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_clean_error(&o, "--style on a non-style file");
    let e = stderr(&o);
    assert!(!e.contains("TOPSECRETHASH") && !e.contains("root:"), "{e}");
    assert!(e.contains("line 1"), "{e}");
}

#[test]
fn names_with_escapes_are_escaped_and_cut() {
    let dir = folder("names");
    let obj = dir.join("names.obj");
    let name = format!("\u{1b}]0;pwned\u{7}\u{1b}[2J{}", "m".repeat(1_000_000));
    let mut f = std::fs::File::create(&obj).unwrap();
    writeln!(f, "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl {name}\nf 1 2 3").unwrap();
    drop(f);
    let o = run(&["info", obj.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    for stream in [&o.stderr, &o.stdout] {
        let text = String::from_utf8_lossy(stream);
        assert!(
            !text.contains('\u{1b}') && !text.contains('\u{7}'),
            "raw escapes printed"
        );
        assert!(text.len() < 20_000, "{} bytes printed", text.len());
    }
    let e = stderr(&o);
    assert!(e.contains("\\u{1b}"), "the name is shown escaped: {e}");
}

#[test]
fn binary_stl_with_trailing_bytes_loads() {
    let dir = folder("stl-trailing");
    let stl = dir.join("part.stl");
    let mut data = vec![b' '; 80];
    data.extend_from_slice(&1u32.to_le_bytes());
    data.extend_from_slice(&[0; 12]);
    for v in [[0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in v {
            data.extend_from_slice(&c.to_le_bytes());
        }
    }
    data.extend_from_slice(&[0, 0]);
    data.extend_from_slice(b"\0\0exporter padding\0\0");
    std::fs::write(&stl, &data).unwrap();
    let o = run(&["info", stl.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("longer than") && !e.contains("truncated"), "{e}");
}

/// A unit cube as OBJ text, scaled by `k` and moved by `offset`.
fn cube_obj(k: f64, offset: f64) -> String {
    let mut s = String::new();
    for i in 0..8 {
        let c = |bit: i32| {
            if i & bit != 0 {
                k * 0.5 + offset
            } else {
                -k * 0.5 + offset
            }
        };
        s.push_str(&format!("v {:e} {:e} {:e}\n", c(1), c(2), c(4)));
    }
    for f in [
        "1 3 4 2", "5 6 8 7", "1 2 6 5", "3 7 8 4", "1 5 7 3", "2 4 8 6",
    ] {
        s.push_str(&format!("f {f}\n"));
    }
    s
}

#[test]
fn extreme_coordinates_render_like_unit_ones() {
    if !gpu_available() {
        return;
    }
    let dir = folder("scales");
    let render = |name: &str, obj: String| {
        let model = dir.join(format!("{name}.obj"));
        std::fs::write(&model, obj).unwrap();
        let out = dir.join(format!("{name}.png"));
        let o = run(&[
            "render",
            model.to_str().unwrap(),
            "--lines",
            "--yaw",
            "30",
            "--pitch",
            "20",
            "--size",
            "96x96",
            "-q",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        read_png(&out).2
    };
    let unit = render("unit", cube_obj(1.0, 0.0));
    let background = unit
        .chunks_exact(4)
        .filter(|p| p[..3] == [255, 255, 255])
        .count();
    assert!(
        background < unit.len() / 4 - 500,
        "the unit cube is visible"
    );
    for (name, k, off) in [
        ("big", 1e30, 0.0),
        ("small", 1e-30, 0.0),
        ("e19", 1e19, 0.0),
        ("big-off-centre", 1e30, 3e31),
        ("small-off-centre", 1e-30, 5e-29),
    ] {
        let img = render(name, cube_obj(k, off));
        let d = differing_pixels(&unit, &img);
        assert!(
            d < 96 * 96 / 50,
            "{name}: {d} pixels differ from the unit cube"
        );
    }
    // `info` reports the file's own units.
    let model = dir.join("big.obj");
    let o = run(&["info", model.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("5.0000e29"), "{text}");
}

#[test]
fn light_vectors_of_any_scale_light_alike() {
    if !gpu_available() {
        return;
    }
    let dir = folder("lights");
    let render = |light: &str| {
        let out = dir.join(format!("l{}.png", light.len()));
        let o = run(&[
            "render",
            "sphere",
            "--light",
            light,
            "--size",
            "64x64",
            "-q",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{light}: {}", stderr(&o));
        read_png(&out).2
    };
    let one = render("1,1,1");
    for l in ["1e20,1e20,1e20", "1e-25,1e-25,1e-25"] {
        assert_eq!(differing_pixels(&one, &render(l)), 0, "{l}");
    }
    let o = run(&[
        "render",
        "sphere",
        "--light",
        "0,0,0",
        "-o",
        dir.join("z.png").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn read_only_outputs_need_force_and_devices_are_refused() {
    if !gpu_available() {
        return;
    }
    let dir = folder("readonly");
    let out = dir.join("ro.png");
    let args = |extra: &[&str]| {
        let mut a = vec!["render", "cube", "-q", "-o", out.to_str().unwrap()];
        a.extend_from_slice(extra);
        run(&a)
    };
    assert!(args(&["--size", "8x8"]).status.success());
    let mut perm = std::fs::metadata(&out).unwrap().permissions();
    perm.set_readonly(true);
    std::fs::set_permissions(&out, perm).unwrap();
    let before = std::fs::read(&out).unwrap();
    let o = args(&["--size", "9x9"]);
    assert_clean_error(&o, "read-only output");
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&out).unwrap(), before);
    let o = args(&["--size", "9x9", "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(read_png(&out).0, 9);
    #[cfg(unix)]
    {
        let fifo = dir.join("fifo.png");
        let made = Command::new("mkfifo").arg(&fifo).status();
        if made.map(|s| s.success()).unwrap_or(false) {
            let o = run_within(
                &[
                    "render",
                    "cube",
                    "--size",
                    "8x8",
                    "-q",
                    "-o",
                    fifo.to_str().unwrap(),
                ],
                Duration::from_secs(60),
            );
            assert_clean_error(&o, "FIFO output");
            assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
        }
    }
}

#[cfg(unix)]
#[test]
fn a_signal_mid_write_stops_quickly_and_leaves_nothing() {
    if !gpu_available() {
        return;
    }
    let dir = folder("sigterm");
    // A stale temporary from a killed run (a pid that cannot be alive) is swept on start.
    let stale = dir.join(".spin.gif.4194999.tmp");
    std::fs::write(&stale, b"half a gif").unwrap();
    let out = dir.join("spin.gif");
    for signal in [libc::SIGTERM, libc::SIGINT] {
        let child = bin()
            .args([
                "turntable",
                "knot",
                "--frames",
                "100000",
                "--size",
                "64x64",
                "-q",
                "-o",
                out.to_str().unwrap(),
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let pid = child.id() as libc::pid_t;
        // Wait until the GIF's temporary file exists: the write is under way.
        let start = Instant::now();
        let writing = loop {
            let temps: Vec<_> = std::fs::read_dir(&dir)
                .unwrap()
                .flatten()
                .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
                .map(|e| e.file_name())
                .collect();
            if temps
                .iter()
                .any(|t| !t.to_string_lossy().contains("4194999"))
            {
                break true;
            }
            if start.elapsed() > Duration::from_secs(60) {
                break false;
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        assert!(writing, "the turntable never started writing");
        assert!(!stale.exists(), "the stale temporary was not removed");
        std::thread::sleep(Duration::from_millis(300));
        // SAFETY: kill only sends a signal to our own child.
        unsafe {
            libc::kill(pid, signal);
        }
        let sent = Instant::now();
        let o = wait_within(child, Duration::from_secs(20), "stopping on a signal");
        let took = sent.elapsed();
        assert!(took < Duration::from_secs(3), "took {took:?} to stop");
        assert_eq!(o.status.code(), Some(130), "{:?}: {}", o.status, stderr(&o));
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert!(left.is_empty(), "left behind: {left:?}");
    }
}

/// Writes a glTF file `name` with the JSON `doc` and its binary buffer beside it.
fn write_gltf(dir: &Path, name: &str, doc: serde_json::Value, bin: &[u8]) -> PathBuf {
    std::fs::write(dir.join(format!("{name}.bin")), bin).unwrap();
    let path = dir.join(format!("{name}.gltf"));
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    path
}

fn floats(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|f| f.to_le_bytes()).collect()
}

/// Address-space limit for the memory tests: enough for the program, far too little for what
/// the hostile files would expand to.
const LIMIT: u64 = 2 << 30;

fn run_limited(args: &[&str]) -> Output {
    let child = limited(LIMIT)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    wait_within(child, Duration::from_secs(120), &args.join(" "))
}

#[test]
fn a_branching_node_hierarchy_does_not_hang() {
    let dir = folder("dag");
    let bin = floats(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    let mut nodes: Vec<serde_json::Value> = (0..40)
        .map(|i| serde_json::json!({ "children": [i + 1, i + 1] }))
        .collect();
    nodes.push(serde_json::json!({ "mesh": 0 }));
    let doc = serde_json::json!({
        "asset": { "version": "2.0" },
        "buffers": [{ "uri": "dag.bin", "byteLength": 36 }],
        "bufferViews": [{ "buffer": 0, "byteLength": 36 }],
        "accessors": [{ "bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                        "min": [0, 0, 0], "max": [1, 1, 0] }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0 } }] }],
        "nodes": nodes,
        "scenes": [{ "nodes": [0] }],
        "scene": 0
    });
    let path = write_gltf(&dir, "dag", doc, &bin);
    let o = run_limited(&["info", path.to_str().unwrap()]);
    let e = stderr(&o);
    assert!(
        matches!(o.status.code(), Some(0 | 1)),
        "{:?}: {e}",
        o.status
    );
    assert!(
        !e.contains("panicked") && !e.contains("memory allocation"),
        "{e}"
    );
}

#[test]
fn instancing_bombs_are_refused_before_they_allocate() {
    let dir = folder("instancing");
    // One 6,000-vertex mesh placed by 10,000 nodes: 60 million vertices from a small file.
    let n = 6000usize;
    let pos: Vec<f32> = (0..n)
        .flat_map(|i| [i as f32, (i % 7) as f32, (i % 13) as f32])
        .collect();
    let bin = floats(&pos);
    let doc = serde_json::json!({
        "asset": { "version": "2.0" },
        "buffers": [{ "uri": "inst.bin", "byteLength": bin.len() }],
        "bufferViews": [{ "buffer": 0, "byteLength": bin.len() }],
        "accessors": [{ "bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3",
                        "min": [0, 0, 0], "max": [n, 6, 12] }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0 } }] }],
        "nodes": (0..10_000).map(|_| serde_json::json!({ "mesh": 0 })).collect::<Vec<_>>(),
        "scenes": [{ "nodes": (0..10_000).collect::<Vec<_>>() }],
        "scene": 0
    });
    let path = write_gltf(&dir, "inst", doc, &bin);
    let o = run_limited(&["info", path.to_str().unwrap()]);
    assert_clean_error(&o, "instancing bomb");
    let e = stderr(&o);
    assert!(
        (e.contains("--max-vertices") || e.contains("--max-triangles")) && e.contains("10000"),
        "{e}"
    );

    // One sparse accessor of 16M elements (no buffer view) used by 64 primitives.
    let mut bin = Vec::new();
    bin.extend_from_slice(&0u32.to_le_bytes());
    bin.extend_from_slice(&floats(&[1.0, 2.0, 3.0]));
    let prims: Vec<_> = (0..64)
        .map(|_| serde_json::json!({ "attributes": { "POSITION": 0 } }))
        .collect();
    let doc = serde_json::json!({
        "asset": { "version": "2.0" },
        "buffers": [{ "uri": "sparse.bin", "byteLength": bin.len() }],
        "bufferViews": [{ "buffer": 0, "byteLength": 4 },
                        { "buffer": 0, "byteOffset": 4, "byteLength": 12 }],
        "accessors": [{ "componentType": 5126, "count": 16_777_216, "type": "VEC3",
                        "min": [0, 0, 0], "max": [1, 2, 3],
                        "sparse": { "count": 1,
                                    "indices": { "bufferView": 0, "componentType": 5125 },
                                    "values": { "bufferView": 1 } } }],
        "meshes": [{ "primitives": prims }],
        "nodes": [{ "mesh": 0 }],
        "scenes": [{ "nodes": [0] }],
        "scene": 0
    });
    let path = write_gltf(&dir, "sparse", doc, &bin);
    let o = run_limited(&["info", path.to_str().unwrap()]);
    assert_clean_error(&o, "sparse bomb");
    assert!(stderr(&o).contains("--max-triangles"), "{}", stderr(&o));
}

/// CRC-32 (IEEE), for patching a PNG header.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 {
                (c >> 1) ^ 0xEDB8_8320
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// A small PNG whose header declares `side` x `side` RGBA pixels (its data is far shorter).
fn png_bomb(side: u32) -> Vec<u8> {
    let mut png = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png, 1, 1);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().unwrap();
        w.write_image_data(&[1, 2, 3, 4]).unwrap();
    }
    // IHDR: length (4) "IHDR" (4) width height ...; CRC over type and data.
    png[16..20].copy_from_slice(&side.to_be_bytes());
    png[20..24].copy_from_slice(&side.to_be_bytes());
    let crc = crc32(&png[12..29]);
    png[29..33].copy_from_slice(&crc.to_be_bytes());
    png
}

#[test]
fn png_decompression_bombs_are_refused_before_decoding() {
    let dir = folder("pngbomb");
    std::fs::write(dir.join("bomb.png"), png_bomb(16384)).unwrap();
    let mut mtl = String::new();
    let mut obj = String::from("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n");
    for (i, name) in ["bomb.png", "./bomb.png", "././bomb.png", "sub/../bomb.png"]
        .iter()
        .cycle()
        .take(8)
        .enumerate()
    {
        mtl.push_str(&format!("newmtl m{i}\nKd 1 1 1\nmap_Kd {name}\n"));
        obj.push_str(&format!("usemtl m{i}\nf 1/1 2/2 3/3\n"));
    }
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    std::fs::write(dir.join("m.mtl"), mtl).unwrap();
    let path = dir.join("bomb.obj");
    std::fs::write(&path, obj).unwrap();
    let o = run_limited(&["info", path.to_str().unwrap()]);
    let e = stderr(&o);
    assert!(o.status.success(), "{:?}: {e}", o.status);
    // Refused by the budget (which is named, with how to raise it), once: the four spellings
    // of the path are one image.
    assert_eq!(e.matches("refused").count(), 1, "{e}");
    assert!(
        e.contains("texture budget") && e.contains("--max-texture"),
        "{e}"
    );
}

#[test]
fn an_image_too_large_for_memory_is_refused_with_the_limit() {
    if !gpu_available() {
        return;
    }
    let out = tmp("huge.png");
    let o = run_limited(&[
        "render",
        "cube",
        "--size",
        "16384x16384",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_clean_error(&o, "--size 16384x16384 under a memory limit");
    let e = stderr(&o);
    assert!(e.contains("16384x16384") && e.contains("--size"), "{e}");
    assert!(!out.exists());
}
