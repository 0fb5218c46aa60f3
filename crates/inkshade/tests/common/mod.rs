//! Helpers shared by the command-line tests.
#![allow(dead_code, reason = "each test file uses a different subset")]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `inkshade` binary, with a private `XDG_RUNTIME_DIR` so Mesa stays quiet.
pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_inkshade"));
    let xdg = std::env::temp_dir().join("inkshade-test-xdg");
    let _ = std::fs::create_dir_all(&xdg);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = std::fs::set_permissions(&xdg, std::fs::Permissions::from_mode(0o700));
    }
    c.env("XDG_RUNTIME_DIR", xdg);
    c
}

/// A path in this test process's own temporary folder.
pub fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("inkshade-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Runs inkshade with `args`, waiting for it to exit.
pub fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("run inkshade")
}

/// Decodes a PNG into (width, height, RGBA8).
pub fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgba);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// What the run printed on stderr.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Whether a wgpu adapter works here; GPU-dependent tests skip visibly when not.
pub fn gpu_available() -> bool {
    let out = tmp("probe.png");
    let o = run(&[
        "render",
        "cube",
        "--size",
        "8x8",
        "-q",
        "-o",
        out.to_str().unwrap(),
    ]);
    if !o.status.success() {
        eprintln!("SKIP: no wgpu adapter: {}", stderr(&o));
    }
    o.status.success()
}
