//! A loaded model on the GPU, ready to render frames: what `render`, `compare` and `turntable`
//! share.

use anyhow::{Context, Result};
use glam::Vec4;
use inkshade_core::camera::{Camera, CameraParams};
use inkshade_core::linework::{LineStats, Linework};
use inkshade_core::style::Style;
use inkshade_gpu::{Frame, FrameOptions, GpuMesh, Renderer, StrokeDepth};

use crate::model::Model;

/// What a frame looks like, besides the style.
#[derive(Clone, Copy, Debug)]
pub struct View {
    /// The orbit camera.
    pub camera: CameraParams,
    /// Image size in pixels.
    pub size: (u32, u32),
    /// Linear RGBA background (alpha 0: transparent).
    pub background: Vec4,
    /// Whether the surface is shaded; `false` draws lines only (the surface still hides the
    /// lines behind it).
    pub surface: bool,
}

/// The camera for `view` around `model`'s bounding sphere `sphere` (what every command uses, so
/// stills, turntable frames and SVGs line up). A camera distance given in the file's units is
/// converted to the units the model is rendered in (they differ for models of extreme size).
pub fn camera_for(model: &Model, sphere: (glam::Vec3, f32), view: &View) -> Camera {
    let mut params = view.camera;
    if let Some(d) = params.distance {
        params.distance = Some(model.rescale.length_to_rendered(f64::from(d)) as f32);
    }
    Camera::frame_sphere(sphere.0, sphere.1, &params, view.size.0, view.size.1)
}

/// A model uploaded to a renderer, with its reusable line pipeline.
pub struct Scene {
    /// The prepared model.
    pub model: Model,
    gpu_mesh: GpuMesh,
    linework: Linework,
    sphere: (glam::Vec3, f32),
}

impl Scene {
    /// Uploads `model` to `renderer`.
    pub fn new(model: Model, renderer: &mut Renderer) -> Result<Self> {
        let sphere = model
            .prepared
            .mesh
            .bounding_sphere()
            .with_context(|| format!("{}: the model has no triangles", model.spec))?;
        let mut gpu_mesh = renderer.upload(&model.prepared.mesh)?;
        gpu_mesh.set_closed(model.prepared.report.is_closed());
        // Open: cull in the frames where that is exact (see `HoleCaps`).
        gpu_mesh.set_hole_caps(model.caps.clone().and_then(Result::ok));
        crate::malloc::release_freed_memory();
        Ok(Self {
            model,
            gpu_mesh,
            linework: Linework::new(),
            sphere,
        })
    }

    /// The camera for `view`.
    pub fn camera(&self, view: &View) -> Camera {
        camera_for(&self.model, self.sphere, view)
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
    pub fn model_and_linework(&mut self) -> (&Model, &mut Linework) {
        (&self.model, &mut self.linework)
    }

    /// Extracts (and chains) the lines of a frame without drawing it, so that a slice of an
    /// animation starts with the facing history the frames before it would have left.
    pub fn advance_lines(&mut self, style: &Style, view: &View) -> Result<()> {
        let camera = self.camera(view);
        let (mesh, topo) = (&self.model.prepared.mesh, &self.model.prepared.topology);
        self.linework
            .extract_and_chain(mesh, topo, &camera, &style.lines)
            .with_context(|| format!("{}: line extraction", self.model.spec))?;
        Ok(())
    }

    /// Renders one frame, with its report: lines are recomputed for this camera (Eq. 6 every
    /// frame).
    pub fn frame(&mut self, renderer: &mut Renderer, style: &Style, view: &View) -> Result<Frame> {
        let camera = self.camera(view);
        let mesh = &self.model.prepared.mesh;
        let topo = &self.model.prepared.topology;
        let strokes = if style.lines.enabled {
            Some(
                self.linework
                    .frame(mesh, topo, &camera, &style.shading, &style.lines)
                    .with_context(|| format!("{}: line extraction", self.model.spec))?,
            )
        } else {
            None
        };
        let opts = {
            let mut o = FrameOptions::default();
            o.width = view.size.0;
            o.height = view.size.1;
            o.background = view.background.to_array();
            o.surface = view.surface;
            o
        };
        Ok(renderer.render_lines(
            &self.gpu_mesh,
            &camera,
            &style.shading,
            &opts,
            strokes,
            StrokeDepth::default(),
        )?)
    }
}
