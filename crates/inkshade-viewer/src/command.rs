//! The `inkshade render ...` command line that reproduces the current view.
//!
//! Shading and line parameters go through a style file (`--style FILE.toml`, the same TOML the
//! panel saves), because flags cannot express everything a style holds (band colours, rim
//! colour, ...). The camera goes through `--up`, `--yaw`, `--pitch`, `--target`, `--distance`,
//! `--pan`, `--fov`, `--ortho`: the viewer keeps the look-at point and distance it framed the
//! model with, so the command names them and `render` shows the same picture.

use std::path::Path;

use inkshade_core::camera::CameraParams;
use inkshade_gpu::BackendChoice;

/// What the command must reproduce.
pub(crate) struct CommandSpec<'a> {
    /// The model argument.
    pub model: &'a str,
    /// The style file the command refers to (written by the caller).
    pub style_path: &'a Path,
    /// Yaw, pitch, distance, fov, ortho.
    pub camera: &'a CameraParams,
    /// Output size in pixels.
    pub size: (u32, u32),
    /// Linear RGBA background.
    pub background: [f32; 4],
    /// Backend.
    pub backend: BackendChoice,
    /// Output image.
    pub output: &'a Path,
}

/// Quotes `s` for a POSIX shell when it holds anything but safe characters.
pub(crate) fn shell_quote(s: &str) -> String {
    let safe = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./:,=+@%".contains(c));
    if safe {
        s.to_owned()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// A number as the shortest text that parses back to the same `f32`.
fn num(x: f32) -> String {
    let s = format!("{x}");
    if s == "-0" { "0".to_owned() } else { s }
}

/// The command line (one line, shell-quoted).
pub(crate) fn render_command(spec: &CommandSpec<'_>) -> String {
    let cam = spec.camera;
    let mut args: Vec<String> = vec![
        "inkshade".into(),
        "render".into(),
        shell_quote(spec.model),
        "--style".into(),
        shell_quote(&spec.style_path.to_string_lossy()),
        "--size".into(),
        format!("{}x{}", spec.size.0, spec.size.1),
        format!("--up={}", cam.up.name()),
        format!("--yaw={}", num(cam.yaw_deg)),
        format!("--pitch={}", num(cam.pitch_deg)),
    ];
    if let Some(t) = cam.target {
        args.push(format!("--target={},{},{}", num(t.x), num(t.y), num(t.z)));
    }
    if let Some(d) = cam.distance {
        args.push(format!("--distance={}", num(d)));
    }
    if cam.pan != glam::Vec2::ZERO {
        args.push(format!("--pan={},{}", num(cam.pan.x), num(cam.pan.y)));
    }
    if cam.fov_deg != CameraParams::default().fov_deg {
        args.push(format!("--fov={}", num(cam.fov_deg)));
    }
    if cam.ortho {
        args.push("--ortho".into());
    }
    if spec.background != [1.0; 4] {
        let [r, g, b, a] = spec.background.map(num);
        args.push(format!("--background={r},{g},{b},{a}"));
    }
    match spec.backend {
        BackendChoice::Auto => {}
        BackendChoice::Vulkan => args.push("--backend=vulkan".into()),
        BackendChoice::Gl => args.push("--backend=gl".into()),
    }
    args.push("-o".into());
    args.push(shell_quote(&spec.output.to_string_lossy()));
    args.join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoting() {
        assert_eq!(shell_quote("models/bunny.obj"), "models/bunny.obj");
        assert_eq!(shell_quote("my model.obj"), "'my model.obj'");
        assert_eq!(shell_quote("it's"), "'it'\\''s'");
        assert_eq!(shell_quote(""), "''");
    }

    #[test]
    fn command_carries_camera_and_style() {
        let cam = {
            let mut o = CameraParams::default();
            o.yaw_deg = -32.5;
            o.pitch_deg = 12.0;
            o.distance = Some(3.25);
            o.ortho = true;
            o.up = inkshade_core::camera::UpAxis::Z;
            o.target = Some(glam::Vec3::new(1.0, -2.5, 0.0));
            o.pan = glam::Vec2::new(0.25, -0.1);
            o
        };
        let cmd = render_command(&CommandSpec {
            model: "/tmp/a b.obj",
            style_path: Path::new("view.toml"),
            camera: &cam,
            size: (640, 480),
            background: [1.0; 4],
            backend: BackendChoice::Vulkan,
            output: Path::new("out.png"),
        });
        assert_eq!(
            cmd,
            "inkshade render '/tmp/a b.obj' --style view.toml --size 640x480 --up=z --yaw=-32.5 \
             --pitch=12 --target=1,-2.5,0 --distance=3.25 --pan=0.25,-0.1 --ortho \
             --backend=vulkan -o out.png"
        );
        // Auto distance, default fov and background add no flags.
        let cmd = render_command(&CommandSpec {
            model: "knot",
            style_path: Path::new("s.toml"),
            camera: &CameraParams::default(),
            size: (10, 20),
            background: [0.0, 0.0, 0.0, 1.0],
            backend: BackendChoice::Auto,
            output: Path::new("o.png"),
        });
        assert_eq!(
            cmd,
            "inkshade render knot --style s.toml --size 10x20 --up=y --yaw=0 --pitch=0 \
             --background=0,0,0,1 -o o.png"
        );
    }
}
