//! A loaded model on the GPU, ready to render frames: what `render`, `compare` and `turntable`
//! share.

use std::borrow::Cow;

use anyhow::{Context, Result};
use glam::Vec4;
use inkshade_core::camera::{Camera, CameraParams, UpAxis};
use inkshade_core::framing::turntable_points;
use inkshade_core::line_sets::LineSetPass;
use inkshade_core::linework::LineStats;
use inkshade_core::stroke::StrokeMesh;
use inkshade_core::style::Style;
use inkshade_core::up_axis::UpChoice;
use inkshade_gpu::{Frame, FrameOptions, GpuMesh, Renderer, StrokeDepth};

use crate::model::Model;

/// What a frame looks like, besides the style.
#[derive(Clone, Copy, Debug)]
pub struct View {
    /// The orbit camera (its `up` is replaced by [`View::up`] resolved for each model).
    pub camera: CameraParams,
    /// The up axis, or `auto` for each model's convention.
    pub up: UpChoice,
    /// Frame the model's bounding cylinder about the up axis instead of its outline, so that
    /// every yaw of a turntable gets the same distance.
    pub turntable: bool,
    /// Add creases on CAD-like models (`--creases auto`; see
    /// [`inkshade_core::shape_kind`]).
    pub auto_creases: bool,
    /// Image size in pixels.
    pub size: (u32, u32),
    /// Linear RGBA background (alpha 0: transparent).
    pub background: Vec4,
    /// Whether the surface is shaded; `false` draws lines only (the surface still hides the
    /// lines behind it).
    pub surface: bool,
}

/// The up axis `view` asks for on `model`.
pub fn up_for(model: &Model, view: &View) -> UpAxis {
    match view.up {
        UpChoice::Axis(a) => a,
        _ => model.auto_up.axis,
    }
}

/// `style` for `model`: with creases added when `view` asks for them on CAD-like models.
pub fn style_for<'a>(model: &Model, style: &'a Style, view: &View) -> Cow<'a, Style> {
    if view.auto_creases && style.lines.enabled && !style.lines.crease && model.shape.cad_like {
        let mut s = style.clone();
        s.lines.crease = true;
        Cow::Owned(s)
    } else {
        Cow::Borrowed(style)
    }
}

/// The camera for `view` of `model`, fitted to the projected outline of the vertices its
/// triangles use (what every command uses, so stills, turntable frames and SVGs line up). A
/// camera distance or look-at point given in the file's units is converted to the units the
/// model is rendered in (they differ for models of extreme size).
pub fn camera_for(model: &Model, view: &View) -> Camera {
    let mut params = view.camera;
    params.up = up_for(model, view);
    let r = &model.rescale;
    if let Some(d) = params.distance {
        params.distance = Some(r.length_to_rendered(f64::from(d)) as f32);
    }
    if let Some(t) = params.target {
        params.target = Some(((t.as_dvec3() - r.offset) * r.scale).as_vec3());
    }
    let (w, h) = view.size;
    if view.turntable {
        Camera::fit(
            &turntable_points(&model.frame_points, params.up),
            &params,
            w,
            h,
        )
    } else {
        Camera::fit(&model.frame_points, &params, w, h)
    }
}

/// A model uploaded to a renderer, with its reusable line pipeline.
pub struct Scene {
    /// The prepared model.
    pub model: Model,
    gpu_mesh: GpuMesh,
    linework: LineSetPass,
}

impl Scene {
    /// Uploads `model` to `renderer`.
    pub fn new(model: Model, renderer: &mut Renderer) -> Result<Self> {
        if model.frame_points.is_empty() {
            anyhow::bail!("{}: the model has no triangles", model.spec);
        }
        let mut gpu_mesh = renderer.upload(&model.prepared.mesh)?;
        gpu_mesh.set_closed(model.prepared.report.is_closed());
        // Open: cull in the frames where that is exact (see `HoleCaps`).
        gpu_mesh.set_hole_caps(model.caps.clone().and_then(Result::ok));
        crate::malloc::release_freed_memory();
        Ok(Self {
            model,
            gpu_mesh,
            linework: LineSetPass::new(),
        })
    }

    /// The camera for `view`.
    pub fn camera(&self, view: &View) -> Camera {
        camera_for(&self.model, view)
    }

    /// Time the mesh upload took.
    pub fn upload_time(&self) -> std::time::Duration {
        self.gpu_mesh.upload_time()
    }

    /// The last frame's line statistics.
    pub fn line_stats(&self) -> LineStats {
        self.linework.stats()
    }

    /// The model and the line pipeline (which keeps the previous frame's facing, for
    /// hysteresis), borrowed together.
    pub fn model_and_linework(&mut self) -> (&Model, &mut LineSetPass) {
        (&self.model, &mut self.linework)
    }

    /// Extracts (and chains) the lines of a frame without drawing it, so that a slice of an
    /// animation starts with the facing history the frames before it would have left.
    pub fn advance_lines(&mut self, style: &Style, view: &View) -> Result<()> {
        let camera = self.camera(view);
        let style = style_for(&self.model, style, view);
        let (mesh, topo) = (&self.model.prepared.mesh, &self.model.prepared.topology);
        self.linework
            .strokes(mesh, topo, &camera, &style.shading, &style.lines)
            .with_context(|| format!("{}: line extraction", self.model.spec))?;
        print_warnings(&mut self.linework);
        Ok(())
    }

    /// Renders one frame, with its report: lines are recomputed for this camera (Eq. 6 every
    /// frame).
    pub fn frame(&mut self, renderer: &mut Renderer, style: &Style, view: &View) -> Result<Frame> {
        let camera = self.camera(view);
        let style = style_for(&self.model, style, view);
        let mesh = &self.model.prepared.mesh;
        let topo = &self.model.prepared.topology;
        let sets: Vec<(&StrokeMesh, StrokeDepth)> = if style.lines.enabled {
            let sets = self
                .linework
                .frame(mesh, topo, &camera, &style.shading, &style.lines)
                .with_context(|| format!("{}: line extraction", self.model.spec))?;
            sets.iter()
                .map(|s| (&s.geometry, StrokeDepth::for_set(s.visibility)))
                .collect()
        } else {
            Vec::new()
        };
        let opts = {
            let mut o = FrameOptions::default();
            o.width = view.size.0;
            o.height = view.size.1;
            o.background = view.background.to_array();
            o.surface = view.surface;
            o
        };
        let mut frame =
            renderer.render_line_sets(&self.gpu_mesh, &camera, &style.shading, &opts, &sets)?;
        print_warnings(&mut self.linework);
        let sh = &style.shading;
        if sh.min_highlight_px > 0.0
            && sh.specular_enabled
            && sh.shading == inkshade_core::illum::ShadingModel::Toon
            && view.surface
        {
            // The highlight mask: the same frame with only the specular term, on black.
            let mask_params = {
                let mut p = sh.clone();
                p.ambient_light = glam::Vec3::ZERO;
                p.diffuse_light = glam::Vec3::ZERO;
                p.specular_light = glam::Vec3::ONE;
                p.specular_material = glam::Vec3::ONE;
                p.rim = None;
                p.aa = inkshade_core::illum::AaMode::None;
                p
            };
            let mut mask_opts = opts;
            mask_opts.background = [0.0, 0.0, 0.0, 1.0];
            let mask = renderer
                .render_lines(
                    &self.gpu_mesh,
                    &camera,
                    &mask_params,
                    &mask_opts,
                    None,
                    StrokeDepth::default(),
                )?
                .image;
            let flags: Vec<bool> = mask.rgba8.chunks_exact(4).map(|p| p[0] > 127).collect();
            let img = &mut frame.image;
            inkshade_core::highlight_size::drop_small_highlights(
                &mut img.rgba8,
                img.width,
                img.height,
                &flags,
                sh.min_highlight_px,
            );
        }
        Ok(frame)
    }
}

/// Prints the line pass's new warnings (a set that selected nothing: once per set).
pub fn print_warnings(linework: &mut LineSetPass) {
    for w in linework.take_warnings() {
        eprintln!("warning: {w}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::load_model;
    use crate::render_args::RenderArgs;
    use clap::Parser;
    use glam::Vec3;
    use inkshade_core::topology::PrepareOptions;

    #[derive(Parser)]
    struct Flags {
        #[command(flatten)]
        render: RenderArgs,
    }

    fn view(args: &[&str]) -> View {
        let mut argv = vec!["test"];
        argv.extend_from_slice(args);
        Flags::parse_from(argv).render.view().unwrap()
    }

    /// A 4 × 3 × 0.4 plate on z = 0 with a round boss (radius 0.6, height 0.5) standing on its
    /// top, as an ASCII STL: a Z-up CAD part.
    fn plate_with_boss_stl() -> std::path::PathBuf {
        let mut tris: Vec<[Vec3; 3]> = Vec::new();
        let mut quad = |a: Vec3, b: Vec3, c: Vec3, d: Vec3| {
            tris.push([a, b, c]);
            tris.push([a, c, d]);
        };
        let (x, y, t) = (2.0, 1.5, 0.4);
        let p = |px: f32, py: f32, pz: f32| Vec3::new(px, py, pz);
        quad(p(-x, -y, 0.0), p(-x, y, 0.0), p(x, y, 0.0), p(x, -y, 0.0)); // bottom, -Z
        quad(p(-x, -y, 0.0), p(x, -y, 0.0), p(x, -y, t), p(-x, -y, t)); // -Y
        quad(p(x, -y, 0.0), p(x, y, 0.0), p(x, y, t), p(x, -y, t)); // +X
        quad(p(x, y, 0.0), p(-x, y, 0.0), p(-x, y, t), p(x, y, t)); // +Y
        quad(p(-x, y, 0.0), p(-x, -y, 0.0), p(-x, -y, t), p(-x, y, t)); // -X
        quad(p(-x, -y, t), p(x, -y, t), p(x, y, t), p(-x, y, t)); // top, +Z
        // The boss stands on the top: a 16-sided prism with its own top.
        let n = 16;
        let (r, hb) = (0.6, 0.5);
        let ring = |k: usize, z: f32| {
            let a = k as f32 / n as f32 * std::f32::consts::TAU;
            p(r * a.cos(), r * a.sin(), z)
        };
        for k in 0..n {
            let (a, b) = (ring(k, t), ring(k + 1, t));
            tris.push([a, b, ring(k + 1, t + hb)]);
            tris.push([a, ring(k + 1, t + hb), ring(k, t + hb)]);
            tris.push([p(0.0, 0.0, t + hb), ring(k, t + hb), ring(k + 1, t + hb)]);
        }
        let mut text = String::from("solid plate\n");
        for [a, b, c] in &tris {
            let nrm = (*b - *a).cross(*c - *a).normalize_or_zero();
            text += &format!("facet normal {} {} {}\nouter loop\n", nrm.x, nrm.y, nrm.z);
            for v in [a, b, c] {
                text += &format!("vertex {} {} {}\n", v.x, v.y, v.z);
            }
            text += "endloop\nendfacet\n";
        }
        text += "endsolid plate\n";
        let dir = std::env::temp_dir().join(format!("inkshade-scene-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // One file per call: the tests run in parallel, and a shared file could be read while
        // another test rewrites it.
        static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let k = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let path = dir.join(format!("plate-{k}.stl"));
        std::fs::write(&path, text).unwrap();
        path
    }

    fn plate() -> Model {
        let path = plate_with_boss_stl();
        load_model(path.to_str().unwrap(), None, &PrepareOptions::default()).unwrap()
    }

    #[test]
    fn a_z_up_stl_part_is_seen_from_above_at_an_angle() {
        let model = plate();
        assert_eq!(model.auto_up.axis, UpAxis::Z, "{}", model.auto_up.reason);
        let cam = camera_for(&model, &view(&[]));
        // The top face's normal (+Z) in view space: toward the viewer, and up in the picture,
        // but not head-on (a plan view) nor edge-on.
        let n = cam.view.transform_vector3(Vec3::Z);
        assert!(n.z > 0.2 && n.z < 0.8, "{n}");
        assert!(n.y > 0.6, "{n}");
        assert!(n.x.abs() < 1e-4, "yaw turns about the plate's normal: {n}");
        // Projected, the normal points up the image (toward smaller pixel y).
        let (a, b) = (cam.project(Vec3::ZERO), cam.project(Vec3::Z * 0.1));
        assert!(b.y < a.y && (b.x - a.x).abs() < 0.5, "{a} {b}");
        // `--up y` reads the same file as Y-up: the plate is then seen edge-on from its -Y..+Y
        // side, and its normal points at the viewer's right or left, not up.
        let cam = camera_for(&model, &view(&["--up", "y", "--view", "front"]));
        let n = cam.view.transform_vector3(Vec3::Z);
        assert!(n.y.abs() < 1e-4, "{n}");
    }

    #[test]
    fn a_turntable_spins_about_the_plate_normal() {
        let model = plate();
        let base = View {
            turntable: true,
            ..view(&[])
        };
        let mut first = None;
        for k in 0..8 {
            let mut v = base;
            v.camera.yaw_deg += k as f32 * 45.0;
            let cam = camera_for(&model, &v);
            // The plate normal keeps its place in the picture, the eye its height, and the
            // eye circles the vertical axis through the plate's centre at one distance.
            let n = cam.view.transform_vector3(Vec3::Z);
            let horizontal = cam.eye.truncate().length();
            let now = (n, cam.eye.z, horizontal);
            let (n0, z0, h0): (Vec3, f32, f32) = *first.get_or_insert(now);
            assert!((n - n0).length() < 1e-4, "frame {k}: {n} vs {n0}");
            assert!((cam.eye.z - z0).abs() < 1e-3 * z0.abs().max(1.0));
            assert!(
                (horizontal - h0).abs() < 2e-3 * h0,
                "frame {k}: {horizontal} vs {h0}"
            );
        }
    }

    #[test]
    fn wide_and_tall_images_are_filled_to_the_margin() {
        let model = plate();
        for (w, h) in [(1920u32, 1080u32), (1080, 1920)] {
            let size = format!("{w}x{h}");
            let v = view(&["--size", &size]);
            let cam = camera_for(&model, &v);
            let (mut x0, mut x1, mut y0, mut y1) = (f32::MAX, f32::MIN, f32::MAX, f32::MIN);
            for p in &model.frame_points {
                let s = cam.project(*p);
                (x0, x1) = (x0.min(s.x), x1.max(s.x));
                (y0, y1) = (y0.min(s.y), y1.max(s.y));
            }
            let m = crate::render_args::DEFAULT_MARGIN * w.min(h) as f32;
            let (wf, hf) = (w as f32, h as f32);
            let touch_x = (x0 - m).abs() <= 2.0 && (wf - m - x1).abs() <= 2.0;
            let touch_y = (y0 - m).abs() <= 2.0 && (hf - m - y1).abs() <= 2.0;
            assert!(
                touch_x || touch_y,
                "{size}: x {x0}..{x1}, y {y0}..{y1}, margin {m}"
            );
            assert!(x0 >= m - 2.0 && x1 <= wf - m + 2.0 && y0 >= m - 2.0 && y1 <= hf - m + 2.0);
            // The wide plate constrains the 9:16 picture's width.
            if w < h {
                assert!(touch_x, "{size}");
            }
        }
    }

    #[test]
    fn unused_vertices_do_not_shrink_the_model() {
        let dir = std::env::temp_dir().join(format!("inkshade-unused-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("tri.obj");
        std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 100 100 100\nf 1 2 3\n").unwrap();
        let model = load_model(path.to_str().unwrap(), None, &PrepareOptions::default()).unwrap();
        assert!(model.frame_points.iter().all(|p| p.max_element() <= 1.0));
        let cam = camera_for(&model, &view(&["--view", "front", "--size", "200x200"]));
        let (a, b) = (cam.project(Vec3::ZERO), cam.project(Vec3::X));
        assert!(b.x - a.x > 150.0, "the triangle fills the picture: {a} {b}");
    }
}
